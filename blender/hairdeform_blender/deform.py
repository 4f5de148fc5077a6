"""The deformer inside Blender: capture at a rest frame, cook on every frame change.

How a groom is deformed (docs/DESIGN.md, "Blender add-on"):

- The groom object's own curves are the rest groom and are never overwritten. Capture copies
  the guides (and the skin) as evaluated at the rest frame, in the groom's object space, into
  datablocks the groom's settings point to, so that a saved file deforms again when reopened.
- On every frame change (viewport, render, USD / Alembic export) the handler reads the evaluated
  guides with `foreach_get`, cooks with `Deformer.cook_into` into a float32 buffer, and stores it
  as the point attribute `hairdeform_P` with `foreach_set`.
- A Geometry Nodes modifier, first on the groom, sets the positions from that attribute and
  removes it. Being a modifier it also makes exporters treat the groom as animated: a Curves
  object without one is written as one static sample.

The `hairdeform.Deformer` (capture, binding) is built on first use and kept per groom until a
parameter, the rest data or the groom's topology changes.
"""

from dataclasses import dataclass, field

import bpy
import numpy as np

import hairdeform as hd

from . import bridge

MODIFIER_NAME = "hairdeform"
NODE_GROUP_NAME = "hairdeform deformed positions"


@dataclass
class GroomState:
    """What the add-on keeps for one groom between frames (not saved in the file)."""

    key: tuple = ()
    deformer: object = None
    out: np.ndarray = None
    guide_buffer: np.ndarray = None
    error: str = ""
    frame_warnings: list = field(default_factory=list)


_states = {}
_capturing = False


def state(groom):
    """The runtime state of `groom` (an Object), created empty."""
    return _states.setdefault(groom.session_uid, GroomState())


def forget(groom=None):
    """Drops the built deformer of `groom` (all grooms when None); the next cook rebuilds it."""
    if groom is None:
        _states.clear()
    else:
        _states.pop(groom.session_uid, None)


def status(groom):
    """What the panel shows: capture counts, warnings and the last error, as a dict."""
    s = _states.get(groom.session_uid)
    settings = groom.hairdeform
    out = {"captured": settings.rest_guides is not None, "error": "", "warnings": [],
           "curves": 0, "captured_curves": 0, "uncaptured_curves": 0, "uncaptured_ids": []}
    if s is None:
        return out
    out["error"] = s.error
    if s.deformer is not None:
        stats = s.deformer.capture_stats
        out["curves"] = stats["curves"]
        out["captured_curves"] = stats["captured"]
        out["uncaptured_curves"] = len(stats["uncaptured_curves"])
        out["uncaptured_ids"] = list(stats["uncaptured_curves"])
        out["warnings"] = list(s.deformer.warnings) + list(s.frame_warnings)
    return out


def parameters(groom):
    """The node parameters of `groom` as `hairdeform.Deformer` keywords (properties + scene fps)."""
    from .properties import PARAMETER_KEYS

    settings = groom.hairdeform
    values = {}
    for key in PARAMETER_KEYS:
        value = getattr(settings, key)
        values[key] = value if isinstance(value, (bool, int, str)) else float(value)
    render = bpy.context.scene.render
    values["fps"] = render.fps / render.fps_base
    return values


def node_group():
    """The Geometry Nodes group of the add-on's modifier, created once per file."""
    group = bpy.data.node_groups.get(NODE_GROUP_NAME)
    if group is not None:
        return group
    group = bpy.data.node_groups.new(NODE_GROUP_NAME, "GeometryNodeTree")
    group.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    group.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    nodes, links = group.nodes, group.links
    group_in = nodes.new("NodeGroupInput")
    group_out = nodes.new("NodeGroupOutput")
    deformed = nodes.new("GeometryNodeInputNamedAttribute")
    deformed.data_type = "FLOAT_VECTOR"
    deformed.inputs["Name"].default_value = bridge.DEFORMED_ATTRIBUTE
    set_position = nodes.new("GeometryNodeSetPosition")
    remove = nodes.new("GeometryNodeRemoveAttribute")
    remove.inputs["Name"].default_value = bridge.DEFORMED_ATTRIBUTE
    links.new(group_in.outputs[0], set_position.inputs["Geometry"])
    # Only where the attribute exists: without it (not cooked, or a failed cook) the groom rests.
    links.new(deformed.outputs["Exists"], set_position.inputs["Selection"])
    links.new(deformed.outputs["Attribute"], set_position.inputs["Position"])
    links.new(set_position.outputs["Geometry"], remove.inputs["Geometry"])
    links.new(remove.outputs["Geometry"], group_out.inputs[0])
    for i, node in enumerate((group_in, deformed, set_position, remove, group_out)):
        node.location = (200 * i, 0)
    return group


def ensure_modifier(groom):
    """Puts the add-on's modifier first on `groom` (later modifiers see the deformed curves)."""
    modifier = groom.modifiers.get(MODIFIER_NAME)
    if modifier is None or modifier.type != "NODES":
        modifier = groom.modifiers.new(MODIFIER_NAME, "NODES")
    modifier.node_group = node_group()
    index = groom.modifiers.find(modifier.name)
    if index != 0:
        groom.modifiers.move(index, 0)
    return modifier


def _groom_space(groom, other, depsgraph):
    """The matrix from the object space of `other` (evaluated) to the groom's."""
    return (groom.evaluated_get(depsgraph).matrix_world.inverted()
            @ other.evaluated_get(depsgraph).matrix_world)


def _check_curves(obj, what):
    if obj is None:
        raise ValueError(f"no {what} object set")
    if obj.type != "CURVES":
        raise ValueError(f"{what} '{obj.name}' is a {obj.type} object, not hair Curves")


def capture(groom, rest_frame=None, context=None):
    """Captures `groom` from its guides (and skin) as evaluated at `rest_frame` (default: the
    settings' rest frame), stores the rest data and deforms the current frame. Raises ValueError
    with a one-line message on bad input; the message is also shown in the panel."""
    global _capturing
    context = context or bpy.context
    settings = groom.hairdeform
    _check_curves(groom, "groom")
    _check_curves(settings.guides, "guides")
    if settings.guides == groom:
        raise ValueError(f"'{groom.name}' cannot be its own guides")
    if settings.skin is not None and settings.skin.type != "MESH":
        raise ValueError(f"skin '{settings.skin.name}' is a {settings.skin.type} object, not a mesh")
    if rest_frame is not None:
        settings.rest_frame = rest_frame
    scene = context.scene
    frame, subframe = scene.frame_current, scene.frame_subframe
    _capturing = True
    try:
        scene.frame_set(settings.rest_frame)
        depsgraph = context.evaluated_depsgraph_get()
        guides = settings.guides.evaluated_get(depsgraph)
        rest_guides = bridge.to_hairdeform(guides.data, _groom_space(groom, guides, depsgraph))
        rest_skin = None
        if settings.skin is not None:
            skin = settings.skin.evaluated_get(depsgraph)
            rest_skin = bpy.data.meshes.new_from_object(skin)
            rest_skin.transform(_groom_space(groom, skin, depsgraph))
    finally:
        scene.frame_set(frame, subframe=subframe)
        _capturing = False
    if rest_guides.curves_num == 0:
        raise ValueError(f"guides '{settings.guides.name}' have no curves at frame {settings.rest_frame}")
    stored = settings.rest_guides or bpy.data.hair_curves.new(f"{groom.name} rest guides")
    bridge.to_blender(stored, rest_guides)
    settings.rest_guides = stored
    old_skin = settings.rest_skin
    settings.rest_skin = None
    if old_skin is not None and old_skin.users == 0:
        bpy.data.meshes.remove(old_skin)
    if rest_skin is not None:
        rest_skin.name = f"{groom.name} rest skin"
        settings.rest_skin = rest_skin
    ensure_modifier(groom)
    forget(groom)
    cook(groom, context.evaluated_depsgraph_get())
    error = state(groom).error
    if error:
        raise ValueError(error)


def release(groom):
    """Undoes `capture`: removes the modifier, the rest data and the deformed positions."""
    settings = groom.hairdeform
    modifier = groom.modifiers.get(MODIFIER_NAME)
    if modifier is not None:
        groom.modifiers.remove(modifier)
    for name, collection in (("rest_guides", bpy.data.hair_curves), ("rest_skin", bpy.data.meshes)):
        block = getattr(settings, name)
        setattr(settings, name, None)
        if block is not None and block.users == 0:
            collection.remove(block)
    bridge.clear_deformed(groom.data)
    forget(groom)


def _deformer(groom, s):
    """The built deformer of `groom`, rebuilt when its inputs changed."""
    settings = groom.hairdeform
    params = parameters(groom)
    key = (settings.rest_guides.name, len(settings.rest_guides.points),
           settings.rest_skin.name if settings.rest_skin else "",
           len(groom.data.curves), len(groom.data.points), tuple(sorted(params.items())))
    if s.deformer is not None and s.key == key:
        return s.deformer
    s.deformer, s.key, s.out = None, (), None
    skin = bridge.to_hairdeform_mesh(settings.rest_skin) if settings.rest_skin else None
    s.deformer = hd.Deformer(bridge.to_hairdeform(groom.data), bridge.to_hairdeform(settings.rest_guides),
                             skin, **params)
    s.key = key
    s.out = np.empty((len(groom.data.points), 3), np.float32)
    s.guide_buffer = np.empty((len(settings.rest_guides.points), 3), np.float32)
    return s.deformer


def cook(groom, depsgraph):
    """Deforms `groom` for the frame `depsgraph` is evaluated at. A failure leaves the groom at
    rest and its one-line message in the state (the panel shows it); nothing is raised, since
    this runs inside Blender's frame change."""
    s = state(groom)
    settings = groom.hairdeform
    try:
        _check_curves(settings.guides, "guides")
        deformer = _deformer(groom, s)
        guides = settings.guides.evaluated_get(depsgraph)
        if len(guides.data.points) != len(s.guide_buffer):
            raise ValueError(f"guides '{settings.guides.name}' have {len(guides.data.points)} points "
                             f"at frame {depsgraph.scene.frame_current}, but were captured with "
                             f"{len(s.guide_buffer)}: capture again")
        positions = bridge.transform(bridge.curves_positions(guides.data, s.guide_buffer),
                                     _groom_space(groom, guides, depsgraph))
        skin_points = None
        if settings.rest_skin is not None:
            if settings.skin is None:
                raise ValueError("the groom was captured with a skin, but no skin object is set")
            skin = settings.skin.evaluated_get(depsgraph)
            if len(skin.data.vertices) != len(settings.rest_skin.vertices):
                raise ValueError(f"skin '{settings.skin.name}' has {len(skin.data.vertices)} points, "
                                 f"but was captured with {len(settings.rest_skin.vertices)}")
            skin_points = bridge.transform(bridge.mesh_positions(skin.data), _groom_space(groom, skin, depsgraph))
        deformer.cook_into(positions, out=s.out, skin_anim=skin_points)
        s.frame_warnings = list(deformer.frame_warnings)
        s.error = ""
        bridge.write_deformed(groom.data, s.out)
    except (ValueError, TypeError) as e:  # hd.InputError and hd.ParameterError are ValueErrors
        s.error = str(e)
        bridge.clear_deformed(groom.data)


def deformed_grooms(scene):
    """The captured, enabled grooms of `scene`."""
    return [ob for ob in scene.objects
            if ob.type == "CURVES" and ob.hairdeform.enabled and ob.hairdeform.rest_guides is not None]


@bpy.app.handlers.persistent
def on_frame_change(scene, depsgraph):
    if _capturing:
        return
    for groom in deformed_grooms(scene):
        cook(groom, depsgraph)


@bpy.app.handlers.persistent
def on_load(*_):
    forget()
