"""The skin's volume over the wingbeat with ivorybill's weights and with Blender's automatic weights, side by side.

Blender's "With Automatic Weights" parenting is bone heat (Baran & Popovic 2007), the method an animator would
use instead of ivorybill's weights. This script imports a `wingbeat/specimen.glb` into Blender, measures the
skin's enclosed volume at every frame of its action as exported (ivorybill's weights, deformed by Blender's own
armature), then strips the weights, parents the skin to the same armature with automatic weights, and measures
again. Same mesh, same bones, same animation: only the weights differ.

  blender -b -P tests/bench/blender_auto_weights_bench.py -- RUN/wingbeat/specimen.glb FPS OUT.json

FPS: the cycle's frames per second (frames / period; the sample's 120 frames over 0.125 s: 960), so that glTF's
times fall on Blender's frames.

Writes OUT.json: per weighting the volume's min and max in % of rest, the frame of the max, and the seconds
Blender took for its weights. Blender's bones are its glTF importer's (heads at the joints, tails toward the
child joint), so its heat sees segments close to, not equal to, ivorybill's.
"""
import json
import sys
import time

import bmesh
import bpy

# Debian 12's Blender 3.4.1 runs its glTF importer against numpy 1.24, which removed the np.bool alias the
# importer still uses; it is put back before importing.
import numpy

if not hasattr(numpy, "bool"):
    numpy.bool = bool


def volume(mesh):
    bm = bmesh.new()
    bm.from_mesh(mesh)
    v = bm.calc_volume(signed=True)
    bm.free()
    return v


def volumes_over(scene, skin, frames):
    out = []
    for f in frames:
        scene.frame_set(f)
        evaluated = skin.evaluated_get(bpy.context.evaluated_depsgraph_get())
        mesh = evaluated.to_mesh()
        out.append(volume(mesh))
        evaluated.to_mesh_clear()
    return out


def summary(vols, rest, frames):
    pct = [100.0 * v / rest for v in vols]
    k = max(range(len(pct)), key=lambda i: pct[i])
    return {"min_percent_of_rest": min(pct), "max_percent_of_rest": max(pct), "frame_of_max": frames[k]}


def main():
    args = sys.argv[sys.argv.index("--") + 1:]
    path, fps, out_path = args[0], int(args[1]), args[2]
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    scene.render.fps = fps
    scene.render.fps_base = 1.0
    bpy.ops.import_scene.gltf(filepath=path)
    arm = next(o for o in scene.objects if o.type == "ARMATURE")
    # The export's root (the armature here) scales millimetres to metres. Blender's bone heat fails on a bird
    # a fifth of a metre long ("failed to find solution"), so the scene is worked in millimetres. Volumes are
    # taken on the meshes' own coordinates, millimetres either way.
    arm.scale = (1.0, 1.0, 1.0)
    skin = bpy.data.objects["skin"]
    start, end = (int(round(x)) for x in arm.animation_data.action.frame_range)
    frames = list(range(start, end + 1))
    rest = volume(skin.data)
    result = {"glb": path, "frames": len(frames), "skin_vertices": len(skin.data.vertices),
              "bones": len(arm.data.bones), "rest_volume_mm3": rest}
    result["ivorybill_weights"] = summary(volumes_over(scene, skin, frames), rest, frames)

    # Blender's automatic weights on the same skin and armature, bound in the rest pose.
    scene.frame_set(start)
    for m in list(skin.modifiers):
        skin.modifiers.remove(m)
    skin.vertex_groups.clear()
    matrix = skin.matrix_world.copy()
    skin.parent = None
    skin.matrix_world = matrix
    arm.data.pose_position = "REST"
    bpy.ops.object.select_all(action="DESELECT")
    skin.select_set(True)
    arm.select_set(True)
    bpy.context.view_layer.objects.active = arm
    t0 = time.time()
    bpy.ops.object.parent_set(type="ARMATURE_AUTO")
    seconds = time.time() - t0
    arm.data.pose_position = "POSE"
    weighted = sum(1 for v in skin.data.vertices if len(v.groups) > 0)
    auto = summary(volumes_over(scene, skin, frames), rest, frames)
    auto.update({"seconds": seconds, "vertices_weighted": weighted})
    result["blender_automatic_weights"] = auto
    with open(out_path, "w") as f:
        json.dump(result, f, indent=1)
    print("IVB", json.dumps(result))


main()
