"""Reads the ASCII .geo files hairdeform writes with Python's json module, independently of
hairdeform's own readers, for the real-client checks to compare against."""
import json

import numpy as np


def pairs(block):
    """Houdini's [key, value, key, value, ...] lists as a dict."""
    if isinstance(block, dict):
        return block
    return {block[i]: block[i + 1] for i in range(0, len(block) - 1, 2)}


def read_geo(path):
    """Minimal ASCII .geo reader for what hairdeform writes: tuples, open/closed runs."""
    with open(path) as f:
        doc = pairs(json.load(f))
    out = {"points": doc["pointcount"], "point": {}, "prim": {}, "counts": [], "closed": []}
    topo = pairs(pairs(doc["topology"])["pointref"])["indices"]
    out["vertex_points"] = topo
    attrs = pairs(doc.get("attributes", []))
    for key, domain in (("pointattributes", "point"), ("primitiveattributes", "prim")):
        for definition, data in attrs.get(key, []):
            d = pairs(definition)
            values = pairs(data)
            if d["type"] == "numeric":
                out[domain][d["name"]] = np.array(pairs(values["values"])["tuples"], dtype=float)
            elif d["type"] == "arraydata":
                out[domain][d["name"]] = values["values"]
    for head, body in doc["primitives"]:
        head, body = pairs(head), pairs(body)
        closed = head["type"] == "Polygon_run"
        rle = body["nvertices_rle"]
        for i in range(0, len(rle), 2):
            out["counts"] += [rle[i]] * rle[i + 1]
            out["closed"] += [closed] * rle[i + 1]
    return out
