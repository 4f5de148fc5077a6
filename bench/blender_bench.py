"""Blender's whole frame with the add-on on the benchmark scene (deform_bench's 150,000 x 32
groom, 1,000 guides, K = 4, swing_slide), next to Blender's own Interpolate Curves node making
the same curves from the same guides.

usage (bpy): blender_bench.py SCENE_DIR   prints JSON:
  blender_frame_ms        scene.frame_set with the add-on: the guides change, the handler reads
                          them, cooks into a float32 buffer and writes the groom attribute, the
                          groom's modifier applies it
  interpolate_curves_ms   scene.frame_set with a Geometry Nodes Interpolate Curves modifier
                          (max 4 neighbours) growing the groom's curves at its roots instead
  still_frame_ms          scene.frame_set with the same guide change and nothing deformed
  cook_into_ms, write_ms  the add-on's cook and its foreach_set of the groom attribute, alone
The add-on's and the node's frames are timed alternately, three rounds each, and the fastest
round kept; a round is the median of 3 means of several frames.
"""

import json
import sys

import bpy
import numpy as np

import hairdeform as hd
import hairdeform_blender as hdb
from hairdeform_blender import bridge
from timing import median_ms


def curves_object(name, curves):
    ob = bpy.data.objects.new(name, bpy.data.hair_curves.new(name))
    bridge.to_blender(ob.data, curves)
    bpy.context.scene.collection.objects.link(ob)
    return ob


def timed(frames=6, rounds=5):
    """Milliseconds per `scene.frame_set`, alternating frames 1 and 2 so the guides change."""
    scene = bpy.context.scene
    frame = [0]

    def step():
        frame[0] = frame[0] % 2 + 1
        scene.frame_set(frame[0])

    return median_ms(step, calls=frames, rounds=rounds)


def interpolate_curves_object(groom_curves, guides):
    """A mesh of the groom's roots with an Interpolate Curves modifier from `guides`."""
    roots = groom_curves.positions[groom_curves.offsets[:-1]]
    mesh = bpy.data.meshes.new("roots")
    mesh.vertices.add(len(roots))
    mesh.vertices.foreach_set("co", roots.reshape(-1))
    ob = bpy.data.objects.new("interpolated", mesh)
    bpy.context.scene.collection.objects.link(ob)
    tree = bpy.data.node_groups.new("interpolate", "GeometryNodeTree")
    tree.interface.new_socket("Geometry", in_out="INPUT", socket_type="NodeSocketGeometry")
    tree.interface.new_socket("Geometry", in_out="OUTPUT", socket_type="NodeSocketGeometry")
    group_in, group_out = tree.nodes.new("NodeGroupInput"), tree.nodes.new("NodeGroupOutput")
    info = tree.nodes.new("GeometryNodeObjectInfo")
    info.inputs["Object"].default_value = guides
    interpolate = tree.nodes.new("GeometryNodeInterpolateCurves")
    interpolate.inputs["Max Neighbors"].default_value = 4
    tree.links.new(info.outputs["Geometry"], interpolate.inputs["Guide Curves"])
    tree.links.new(group_in.outputs[0], interpolate.inputs["Points"])
    tree.links.new(interpolate.outputs["Curves"], group_out.inputs[0])
    ob.modifiers.new("interpolate", "NODES").node_group = tree
    return ob


def main(scene_dir):
    hdb.register()
    bpy.ops.wm.read_factory_settings(use_empty=True)
    groom_curves = hd.read(f"{scene_dir}/groom.bgeo.sc")
    rest = hd.read(f"{scene_dir}/guides_rest.bgeo.sc")
    anim = hd.read(f"{scene_dir}/guides_anim.bgeo.sc")
    guides = curves_object("guides", rest)
    shapes = {0: rest.positions.reshape(-1).copy(), 1: anim.positions.reshape(-1).copy(),
              2: rest.positions.reshape(-1).copy()}

    def move_guides(scene, depsgraph=None):
        guides.data.position_data.foreach_set("vector", shapes[scene.frame_current])
        guides.data.update_tag()

    bpy.app.handlers.frame_change_pre.append(move_guides)
    still_ms = timed()

    groom = curves_object("groom", groom_curves)
    groom.hairdeform.guides = guides
    groom.hairdeform.mode = "swing_slide"
    groom.hairdeform.max_guides = 4
    hdb.capture(groom, rest_frame=0)
    status = hdb.status(groom)
    if status["error"]:
        sys.exit(f"blender_bench: {status['error']}")
    interpolated = interpolate_curves_object(groom_curves, guides)
    made = interpolated.evaluated_get(bpy.context.evaluated_depsgraph_get()).evaluated_geometry()
    made_points = len(made.curves.points) if made.curves is not None else 0

    def use(addon):
        """Only the add-on's groom, or only Blender's node, is evaluated on frame changes."""
        groom.hairdeform.enabled = addon
        groom.hide_viewport = not addon
        interpolated.hide_viewport = addon

    # Alternately, three rounds each: the shared machine's speed drifts between runs.
    frame_ms, interpolate_ms = [], []
    for _ in range(3):
        use(True)
        frame_ms.append(timed(rounds=3))
        use(False)
        interpolate_ms.append(timed(rounds=3))
    use(True)

    # The add-on's parts alone: the cook into a float32 buffer, the attribute's foreach_set.
    state = hdb.deform.state(groom)
    guide_points = np.ascontiguousarray(anim.positions)
    cook_ms = median_ms(lambda: state.deformer.cook_into(guide_points, out=state.out), calls=6, rounds=3)
    write_ms = median_ms(lambda: bridge.write_deformed(groom.data, state.out), calls=6, rounds=3)
    print(json.dumps({"curves": groom_curves.curves_num, "points": groom_curves.points_num,
                      "blender_frame_ms": min(frame_ms), "interpolate_curves_ms": min(interpolate_ms),
                      "interpolate_curves_points": made_points, "still_frame_ms": still_ms,
                      "cook_into_ms": cook_ms, "write_ms": write_ms}))


if __name__ == "__main__":
    main(sys.argv[1])
