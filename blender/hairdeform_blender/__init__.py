"""hairdeform for Blender: deform a hair Curves groom from animated guide Curves.

In the UI: Properties > Data of the groom > hairdeform: set the guides (and a skin), the rest
frame, press Capture. Headless, from `bpy`:

    import hairdeform_blender
    hairdeform_blender.register()
    groom.hairdeform.guides = guides
    hairdeform_blender.capture(groom, rest_frame=1)
    bpy.context.scene.frame_set(12)          # the groom is deformed
    hairdeform_blender.status(groom)         # counts, warnings, the last error
"""

import bpy

from . import deform, properties, ui
from .deform import capture, cook, release, status

__all__ = ["capture", "cook", "register", "release", "status", "unregister"]


def register():
    bpy.utils.register_class(properties.HairDeformSettings)
    bpy.types.Object.hairdeform = bpy.props.PointerProperty(type=properties.HairDeformSettings)
    for cls in ui.CLASSES:
        bpy.utils.register_class(cls)
    bpy.app.handlers.frame_change_post.append(deform.on_frame_change)
    bpy.app.handlers.load_post.append(deform.on_load)


def unregister():
    for handlers, handler in ((bpy.app.handlers.frame_change_post, deform.on_frame_change),
                              (bpy.app.handlers.load_post, deform.on_load)):
        if handler in handlers:
            handlers.remove(handler)
    for cls in reversed(ui.CLASSES):
        bpy.utils.unregister_class(cls)
    del bpy.types.Object.hairdeform
    bpy.utils.unregister_class(properties.HairDeformSettings)
    deform.forget()
