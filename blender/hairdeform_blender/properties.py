"""The groom's settings: its inputs, the rest data capture stored, and the node parameters.

The parameters are made from `hairdeform.params()` and `hairdeform.param_choices()`, so the
add-on offers every parameter the library has, with the library's defaults. Ranges are left to
the library (SPEC §7): a value it refuses shows the library's message in the panel instead of
being clamped silently.
"""

import bpy

import hairdeform as hd

from . import deform

#: Parameters the add-on does not expose: `fps` is the scene's; the debug outputs and the
#: `delete` of uncaptured curves change the topology, which a Blender groom keeps; the add-on
#: writes no velocity, and `velocity_source = frames` is the command line's (it reads files).
HIDDEN = {"fps", "debug", "debug_ids", "velocity_source"}
HIDDEN_CHOICES = {"uncaptured": {"delete"}}
ANGLES = {"max_angle", "max_angle_relaxed", "twist"}
DISTANCES = {"radius"}

#: The panel's sections; a parameter in none of them is shown under "Other".
SECTIONS = (
    ("Capture", ("radius_mode", "radius", "radius_scale", "radius_scale_relaxed",
                 "spacing_neighbors", "max_angle", "max_angle_relaxed", "min_length_ratio",
                 "min_length_ratio_relaxed", "use_max_length_ratio", "max_length_ratio",
                 "max_length_ratio_relaxed", "max_guides", "iterations", "weight_kernel",
                 "uncaptured")),
    ("Deform", ("mode", "preserve_length", "extrapolation", "tightening", "frame_neighbors")),
    ("Twist", ("use_twist", "twist", "twist_extension")),
)

TOOLTIPS = {
    "radius_mode": "How the capture radius is found: from the guide spacing, or the Radius value",
    "radius": "Search radius before scaling (explicit radius mode)",
    "radius_scale": "Search radius: a multiple of the guide spacing (computed) or of Radius (explicit)",
    "radius_scale_relaxed": "Radius scale of the last capture pass",
    "spacing_neighbors": "Nearest guide roots averaged to measure the guide spacing",
    "max_angle": "Largest angle between a curve's root direction and a guide's",
    "max_angle_relaxed": "Largest angle in the last capture pass",
    "min_length_ratio": "Shortest guide, as a fraction of the curve's length",
    "min_length_ratio_relaxed": "Shortest guide in the last capture pass",
    "use_max_length_ratio": "Refuse guides much longer than the curve",
    "max_length_ratio": "Longest guide, as a multiple of the curve's length",
    "max_length_ratio_relaxed": "Longest guide in the last capture pass",
    "max_guides": "Guides blended per curve",
    "iterations": "Capture passes, each relaxing the limits towards the relaxed values",
    "mode": "How the blended guide moves a curve",
    "preserve_length": "Keep each curve's segment lengths",
    "extrapolation": "How guides shorter than a curve are extended",
    "use_twist": "Apply the Twist parameter along the curves",
    "twist": "Twist at the tip of the guide",
    "twist_extension": "How twist continues past the end of a short guide",
    "tightening": "Pull curves towards their guides (0: off)",
    "uncaptured": "Curves no guide captured: stay at rest, or move with the skin under their root",
    "frame_neighbors": "Nearest guide roots that orient each guide's frame",
    "weight_kernel": "How a curve's guides are weighted by distance",
}


def _changed(self, context):
    """A parameter or input changed: rebuild the deformer and deform the current frame."""
    groom = self.id_data
    deform.forget(groom)
    if self.rest_guides is not None and self.enabled:
        deform.cook(groom, context.evaluated_depsgraph_get())


def _enabled_changed(self, context):
    groom = self.id_data
    if self.enabled:
        _changed(self, context)
    else:
        from . import bridge

        bridge.clear_deformed(groom.data)


#: Choice labels that read differently in Blender, where uncaptured curves stay in the groom.
CHOICE_LABELS = {("uncaptured", "separate"): "Rest", ("uncaptured", "skin"): "Follow skin"}


def _label(key):
    return key.replace("_", " ").capitalize()


def _parameter_property(key, default, choices):
    common = {"name": _label(key), "description": TOOLTIPS.get(key, ""), "update": _changed}
    if key in choices:
        items = [(c, CHOICE_LABELS.get((key, c), _label(c)), "") for c in choices[key] if c not in HIDDEN_CHOICES.get(key, ())]
        return bpy.props.EnumProperty(items=items, default=default, **common)
    if isinstance(default, bool):
        return bpy.props.BoolProperty(default=default, **common)
    if isinstance(default, int):
        return bpy.props.IntProperty(default=default, **common)
    if isinstance(default, float):
        subtype = "ANGLE" if key in ANGLES else "DISTANCE" if key in DISTANCES else "NONE"
        return bpy.props.FloatProperty(default=default, subtype=subtype, precision=4, **common)
    raise TypeError(f"parameter '{key}': no Blender property for {type(default).__name__}")


def _poll_curves(self, obj):
    return obj.type == "CURVES" and obj != self.id_data


def _poll_mesh(_self, obj):
    return obj.type == "MESH"


PARAMETER_KEYS = [k for k in hd.params() if k not in HIDDEN]


def _settings_class():
    defaults, choices = hd.params(), hd.param_choices()
    annotations = {
        "enabled": bpy.props.BoolProperty(name="Enabled", default=True, update=_enabled_changed,
                                          description="Deform the groom on frame changes"),
        "guides": bpy.props.PointerProperty(type=bpy.types.Object, poll=_poll_curves, name="Guides",
                                            description="Animated guide curves (simulation or cache)",
                                            update=_changed),
        "skin": bpy.props.PointerProperty(type=bpy.types.Object, poll=_poll_mesh, name="Skin",
                                          description="Optional animated skin the roots follow",
                                          update=_changed),
        "rest_frame": bpy.props.IntProperty(name="Rest Frame", default=1,
                                            description="Frame the guides and skin are captured at"),
        "rest_guides": bpy.props.PointerProperty(type=bpy.types.Curves, name="Rest Guides",
                                                 description="The guides as captured (set by Capture)"),
        "rest_skin": bpy.props.PointerProperty(type=bpy.types.Mesh, name="Rest Skin",
                                               description="The skin as captured (set by Capture)"),
    }
    for key in PARAMETER_KEYS:
        annotations[key] = _parameter_property(key, defaults[key], choices)
    return type("HairDeformSettings", (bpy.types.PropertyGroup,), {"__annotations__": annotations})


HairDeformSettings = _settings_class()
