"""hairdeform: deform a dense hair groom from animated guide curves (SPEC in docs/SPEC.md).

Arrays are NumPy views on the library's buffers; arrays passed in must be C-contiguous with
the library's dtype (float32 points, int32 offsets), else TypeError names the argument.
"""

import json as _json

from ._hairdeform import (
    Curves,
    Deformer,
    InputError,
    Mesh,
    ParameterError,
    debug_geometry,
    param_choices,
    read,
    read_mesh,
    readable_suffixes,
    writable_suffixes,
    write,
)
from ._hairdeform import _params_json

__all__ = [
    "Curves",
    "Deformer",
    "InputError",
    "Mesh",
    "ParameterError",
    "debug_geometry",
    "param_choices",
    "params",
    "read",
    "read_mesh",
    "readable_suffixes",
    "writable_suffixes",
    "write",
]


def params() -> dict:
    """Every parameter with its default, in SPEC order (what `hairdeform params` prints)."""
    return _json.loads(_params_json())
