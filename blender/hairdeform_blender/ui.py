"""The Capture / Release operators and the panel in Properties > Data of a hair Curves object."""

import bpy

from . import deform
from .properties import PARAMETER_KEYS, SECTIONS


class HAIRDEFORM_OT_capture(bpy.types.Operator):
    """Capture the groom from its guides (and skin) at the rest frame"""

    bl_idname = "hairdeform.capture"
    bl_label = "Capture"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return context.object is not None and context.object.type == "CURVES"

    def execute(self, context):
        try:
            deform.capture(context.object, context=context)
        except ValueError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        s = deform.status(context.object)
        self.report({"INFO"}, f"{s['captured_curves']} of {s['curves']} curves captured")
        return {"FINISHED"}


class HAIRDEFORM_OT_release(bpy.types.Operator):
    """Remove the deformation: the groom shows its rest shape again"""

    bl_idname = "hairdeform.release"
    bl_label = "Release"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        ob = context.object
        return ob is not None and ob.type == "CURVES" and ob.hairdeform.rest_guides is not None

    def execute(self, context):
        deform.release(context.object)
        return {"FINISHED"}


#: Uncaptured curve numbers the panel lists before "...".
UNCAPTURED_LISTED = 8


def draw_status(layout, groom):
    """The capture counts, the warnings and the last error of `groom`."""
    s = deform.status(groom)
    if not s["captured"]:
        layout.label(text="Not captured", icon="INFO")
        return
    if s["error"]:
        box = layout.box()
        box.alert = True
        box.label(text=s["error"], icon="ERROR")
    if s["curves"]:
        row = layout.row()
        row.label(text=f"{s['captured_curves']} of {s['curves']} curves captured")
        if s["uncaptured_curves"]:
            row = layout.row()
            row.alert = True
            ids = s["uncaptured_ids"]
            listed = ", ".join(map(str, ids[:UNCAPTURED_LISTED])) + (", ..." if len(ids) > UNCAPTURED_LISTED else "")
            row.label(text=f"{len(ids)} uncaptured: curve {listed}", icon="ERROR")
    for warning in s["warnings"]:
        layout.label(text=warning, icon="ERROR")


class HAIRDEFORM_PT_groom(bpy.types.Panel):
    bl_label = "hairdeform"
    bl_space_type = "PROPERTIES"
    bl_region_type = "WINDOW"
    bl_context = "data"

    @classmethod
    def poll(cls, context):
        return context.object is not None and context.object.type == "CURVES"

    def draw_header(self, context):
        self.layout.prop(context.object.hairdeform, "enabled", text="")

    def draw(self, context):
        layout = self.layout
        groom = context.object
        settings = groom.hairdeform
        layout.use_property_split = True
        layout.prop(settings, "guides")
        layout.prop(settings, "skin")
        layout.prop(settings, "rest_frame")
        row = layout.row(align=True)
        row.operator(HAIRDEFORM_OT_capture.bl_idname, icon="FILE_REFRESH")
        row.operator(HAIRDEFORM_OT_release.bl_idname, icon="X")
        draw_status(layout, groom)


def _section_panel(title, keys):
    class Section(bpy.types.Panel):
        bl_label = title
        bl_space_type = "PROPERTIES"
        bl_region_type = "WINDOW"
        bl_context = "data"
        bl_parent_id = "HAIRDEFORM_PT_groom"
        bl_options = {"DEFAULT_CLOSED"}

        @classmethod
        def poll(cls, context):
            return context.object is not None and context.object.type == "CURVES"

        def draw(self, context):
            layout = self.layout
            layout.use_property_split = True
            for key in keys:
                layout.prop(context.object.hairdeform, key)

    Section.__name__ = f"HAIRDEFORM_PT_{title.lower()}"
    return Section


def panels():
    """The main panel and one sub-panel per parameter section (and "Other" for the rest)."""
    shown = {k for _, keys in SECTIONS for k in keys}
    sections = [(title, [k for k in keys if k in PARAMETER_KEYS]) for title, keys in SECTIONS]
    other = [k for k in PARAMETER_KEYS if k not in shown]
    if other:
        sections.append(("Other", other))
    return [HAIRDEFORM_PT_groom] + [_section_panel(t, keys) for t, keys in sections]


CLASSES = (HAIRDEFORM_OT_capture, HAIRDEFORM_OT_release, *panels())
