"""Geometry between Blender and hairdeform: flat float32 / int32 buffers moved with
`foreach_get` / `foreach_set`, the only fast path Blender offers (a float64 buffer or a Python
loop is tens of times slower on a groom).

Everything here is pure data conversion; what to deform and when lives in `deform.py`.
"""

import numpy as np

import hairdeform as hd

#: The point attribute the add-on writes the deformed positions into. The groom's own
#: positions stay the rest shape; the add-on's Geometry Nodes modifier moves the points.
DEFORMED_ATTRIBUTE = "hairdeform_P"


def curves_offsets(curves):
    """Point offsets per curve (int32, curves + 1) of a `bpy.types.Curves`."""
    offsets = np.empty(len(curves.curves) + 1, np.int32)
    curves.curve_offset_data.foreach_get("value", offsets)
    return offsets


def curves_positions(curves, out=None):
    """The (P, 3) float32 positions of a `bpy.types.Curves`, into `out` when given."""
    if out is None:
        out = np.empty((len(curves.points), 3), np.float32)
    curves.position_data.foreach_get("vector", out.reshape(-1))
    return out


def to_hairdeform(curves, matrix=None):
    """A `hairdeform.Curves` copy of a Blender Curves datablock (positions through `matrix`)."""
    return hd.Curves(curves_offsets(curves), transform(curves_positions(curves), matrix))


def to_blender(target, source):
    """Fills an empty `bpy.types.Curves` with the curves of a `hairdeform.Curves`."""
    if len(target.curves):
        target.remove_curves()
    sizes = np.diff(source.offsets)
    if len(sizes):
        target.add_curves(sizes.tolist())
        target.set_types(type="POLY")
        target.position_data.foreach_set("vector", np.ascontiguousarray(source.positions).reshape(-1))
    target.update_tag()


def mesh_positions(mesh, out=None):
    """The (V, 3) float32 vertex positions of a `bpy.types.Mesh`."""
    if out is None:
        out = np.empty((len(mesh.vertices), 3), np.float32)
    mesh.vertices.foreach_get("co", out.reshape(-1))
    return out


def to_hairdeform_mesh(mesh, matrix=None):
    """A `hairdeform.Mesh` copy of a Blender mesh (positions through `matrix`)."""
    starts = np.empty(len(mesh.polygons), np.int32)
    mesh.polygons.foreach_get("loop_start", starts)
    face_offsets = np.append(starts, np.int32(len(mesh.loops))).astype(np.int32)
    corners = np.empty(len(mesh.loops), np.int32)
    mesh.loops.foreach_get("vertex_index", corners)
    return hd.Mesh(transform(mesh_positions(mesh), matrix), face_offsets, corners)


def transform(points, matrix):
    """`points` ((N, 3) float32) through a 4x4 `matrix`, in place; None or identity: unchanged
    (so that data already in the groom's space keeps its exact bits)."""
    if matrix is None:
        return points
    m = np.array(matrix, np.float64)
    if np.array_equal(m, np.eye(4)):
        return points
    points[:] = points @ m[:3, :3].T.astype(np.float32) + m[:3, 3].astype(np.float32)
    return points


def write_deformed(curves, positions):
    """Stores the deformed `positions` ((P, 3) float32) on the groom's Curves datablock."""
    attribute = curves.attributes.get(DEFORMED_ATTRIBUTE)
    if attribute is None or attribute.data_type != "FLOAT_VECTOR" or attribute.domain != "POINT":
        if attribute is not None:
            curves.attributes.remove(attribute)
        attribute = curves.attributes.new(DEFORMED_ATTRIBUTE, "FLOAT_VECTOR", "POINT")
    attribute.data.foreach_set("vector", positions.reshape(-1))
    curves.update_tag()


def clear_deformed(curves):
    """Removes the deformed positions: the groom shows its rest shape."""
    attribute = curves.attributes.get(DEFORMED_ATTRIBUTE)
    if attribute is not None:
        curves.attributes.remove(attribute)
        curves.update_tag()
