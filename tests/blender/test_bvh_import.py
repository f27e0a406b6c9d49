"""Imports an SMPL-X BVH written by FreeTalker with Blender's own BVH importer and checks the result.

Run inside Blender (tests/blender/run_blender_tests.sh does this):

    blender -b --factory-startup --python-exit-code 1 -P tests/blender/test_bvh_import.py -- FILE.bvh FRAMES
    <bpy venv>/bin/python tests/blender/test_bvh_import.py -- FILE.bvh FRAMES      # Blender as a Python module

Checks: one armature with the 55 SMPL-X bones, parented as SMPL-X says; an action covering FRAMES frames;
the subject's left on +X and the head above the pelvis after Blender's Y-up → Z-up conversion.
Exits non-zero with a message on the first group of failures.
"""
import json
import os
import sys

import bpy


def patch_bvh_importer_open():
    """Debian's Blender 3.4 importer calls open(path, 'rU'); Python 3.11 removed the 'U' mode.

    Only the importer module's own `open` is replaced (a module global shadows the builtin), so the
    rest of Blender keeps the real one. The operator imports the same module object from sys.modules.
    """
    import builtins

    from io_anim_bvh import import_bvh

    def open_without_universal_newlines(file, mode="r", *args, **kwargs):
        if isinstance(mode, str) and "U" in mode:
            mode = mode.replace("U", "") or "r"
        return builtins.open(file, mode, *args, **kwargs)

    import_bvh.open = open_without_universal_newlines


def smplx_skeleton():
    """Joint names and parents from the project's bundled skeleton (the single source of truth)."""
    here = os.path.dirname(os.path.abspath(__file__))
    assets = os.environ.get("FREETALKER_ASSETS") or os.path.join(here, "..", "..", "assets")
    with open(os.path.join(assets, "skeletons", "smplx_neutral_rest_skeleton.json"), encoding="utf-8") as f:
        data = json.load(f)
    return data["joint_names"], data["parents"]


def check_import(path, expected_frames):
    failures = []
    names, parents = smplx_skeleton()
    before = set(bpy.data.objects)
    result = bpy.ops.import_anim.bvh(filepath=path)
    if result != {"FINISHED"}:
        return [f"import_anim.bvh returned {result}"]
    armatures = [o for o in bpy.data.objects if o not in before and o.type == "ARMATURE"]
    if len(armatures) != 1:
        return [f"expected one new armature, found {len(armatures)}"]
    armature = armatures[0]
    bones = armature.data.bones

    if len(bones) != len(names):
        failures.append(f"expected {len(names)} bones, found {len(bones)}")
    missing = [n for n in names if n not in bones]
    extra = [b.name for b in bones if b.name not in names]
    if missing or extra:
        failures.append(f"bone names differ from SMPL-X: missing {missing}, unexpected {extra}")
    for name, parent in zip(names, parents):
        bone = bones.get(name)
        want = names[parent] if parent >= 0 else None
        got = bone.parent.name if bone is not None and bone.parent is not None else None
        if bone is not None and got != want:
            failures.append(f"bone {name}: parent {got}, SMPL-X has {want}")

    action = armature.animation_data.action if armature.animation_data else None
    if action is None:
        failures.append("the armature has no action")
    else:
        start, end = action.frame_range
        frames = int(round(end - start)) + 1
        if frames != expected_frames:
            failures.append(f"action covers frames {start:g}..{end:g} ({frames} frames), expected {expected_frames}")

    if not missing:
        world = {n: armature.matrix_world @ bones[n].head_local for n in ("pelvis", "head", "left_shoulder", "right_shoulder")}
        if not world["left_shoulder"].x > 0.0 > world["right_shoulder"].x:
            failures.append(f"subject's left is not +X: {world['left_shoulder']} / {world['right_shoulder']}")
        if not world["head"].z > world["pelvis"].z + 0.3:
            failures.append(f"head {world['head']} is not above pelvis {world['pelvis']} (Z up)")
    print(f"imported {path}: {len(bones)} bones, action frames "
          f"{tuple(action.frame_range) if action else None}")
    return failures


def main():
    argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
    if len(argv) != 2:
        print("usage: blender -b --factory-startup --python-exit-code 1 -P test_bvh_import.py -- FILE.bvh FRAMES",
              file=sys.stderr)
        sys.exit(2)
    path, expected_frames = os.path.abspath(argv[0]), int(argv[1])
    if not os.path.isfile(path):
        print(f"FAIL: {path} does not exist", file=sys.stderr)
        sys.exit(1)
    if not hasattr(bpy.ops.import_anim, "bvh"):
        import addon_utils
        addon_utils.enable("io_anim_bvh", default_set=True)
    patch_bvh_importer_open()
    failures = check_import(path, expected_frames)
    if failures:
        for failure in failures:
            print(f"FAIL: {failure}", file=sys.stderr)
        sys.exit(1)
    print("PASS: Blender BVH import")


main()
