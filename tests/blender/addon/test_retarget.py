"""Retargeting generated motion onto the user's own armature (blender/retarget.py, core/retarget.py).

The characters are built here, in non-T rest poses: SMPL-X's joints scaled, both arms lowered 45° into
an A-pose, random bone rolls, bones pointing at their children. A Mixamo rig as the FBX importer leaves
one (`mixamorig:` names, centimetres in a Y-up armature under a 90° X rotation and 0.01 scale) and a
Rigify deform rig (DEF-*, with unmapped second halves of the upper arms and thighs, turned to face +X). Posed by
the new action, the hands and feet must follow the generated joints: relative to the pelvis, scaled by
the leg ratio, turned into the character's facing.
"""
import json
import math

import bpy
import numpy as np
import pytest

import freetalker as ft
from conftest import FAST, ROOT, add_segment, run_blender
from freetalker_blender.blender import compat, generate
from freetalker_blender.core import axes, quaternions as quat

CLI = f"{ROOT}/addon/freetalker_blender/cli.py"
FAST_ARGS = ["--steps", "4", "--method", "ddim", "--threads", "1", "--model", FAST["model"]]
A_POSE_DEGREES = 45.0
TOLERANCE_M = 0.001  # after scaling; the rigs have SMPL-X's proportions, so what is left is float32 keys
MIXAMO = {
    "pelvis": "Hips", "left_hip": "LeftUpLeg", "right_hip": "RightUpLeg", "spine1": "Spine", "left_knee": "LeftLeg",
    "right_knee": "RightLeg", "spine2": "Spine1", "left_ankle": "LeftFoot", "right_ankle": "RightFoot",
    "spine3": "Spine2", "left_foot": "LeftToeBase", "right_foot": "RightToeBase", "neck": "Neck",
    "left_collar": "LeftShoulder", "right_collar": "RightShoulder", "head": "Head", "left_shoulder": "LeftArm",
    "right_shoulder": "RightArm", "left_elbow": "LeftForeArm", "right_elbow": "RightForeArm",
    "left_wrist": "LeftHand", "right_wrist": "RightHand"}
RIGIFY = {"pelvis": "DEF-spine", "spine1": "DEF-spine.001", "spine2": "DEF-spine.002", "spine3": "DEF-spine.003",
          "neck": "DEF-spine.004", "head": "DEF-spine.006"}
for _side, _s in (("left", "L"), ("right", "R")):
    RIGIFY.update({f"{_side}_{j}": f"DEF-{b}.{_s}" for j, b in (
        ("hip", "thigh"), ("knee", "shin"), ("ankle", "foot"), ("foot", "toe"), ("collar", "shoulder"),
        ("shoulder", "upper_arm"), ("elbow", "forearm"), ("wrist", "hand"))})
# Rigify's second limb halves: (unmapped bone, SMPL-X joint it starts halfway to, joint of its parent bone)
RIGIFY_HALVES = [(f"DEF-{b}.{s}.001", f"{side}_{child}", f"{side}_{joint}")
                 for side, s in (("left", "L"), ("right", "R"))
                 for b, joint, child in (("upper_arm", "shoulder", "elbow"), ("thigh", "hip", "knee"))]
TRACKED = ("left_wrist", "right_wrist", "left_ankle", "right_ankle")


def skeleton():
    s = ft.smplx_skeleton()
    return list(s.names), [int(p) for p in s.parents], axes.vectors_to_blender(np.asarray(s.rest))


def a_pose(names, parents, heads):
    heads = heads.copy()
    for side, sign in (("left", -1.0), ("right", 1.0)):
        shoulder = names.index(f"{side}_shoulder")
        turn = quat.from_axis_angle([0.0, 1.0, 0.0], sign * math.radians(A_POSE_DEGREES))
        for j in range(len(names)):
            k = parents[j]
            while k >= 0 and k != shoulder:
                k = parents[k]
            if k == shoulder:
                heads[j] = heads[shoulder] + quat.rotate(turn, heads[j] - heads[shoulder])
    return heads


def build_character(scene, name, bone_names, scale, to_data=lambda p: p, halves=(), skip=()):
    """An armature `name` with a bone per mapped joint (names from `bone_names`), SMPL-X proportions × scale,
    an A-pose, random rolls; `to_data` maps Blender-axes metres to the armature's data space."""
    names, parents, rest = skeleton()
    heads = a_pose(names, parents, scale * rest)
    armature = bpy.data.armatures.new(name)
    rig = bpy.data.objects.new(name, armature)
    scene.collection.objects.link(rig)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode="EDIT")
    rng = np.random.default_rng(11)
    edit = {}
    for j, joint in enumerate(names):
        if joint not in bone_names or joint in skip:
            continue
        bone = armature.edit_bones.new(bone_names[joint])
        child = next((k for k, p in enumerate(parents) if p == j and names[k] in bone_names), None)
        tail = heads[child] if child is not None else heads[j] + 0.05 * scale * np.array([0.0, 0.0, 1.0])
        bone.head, bone.tail = tuple(to_data(heads[j])), tuple(to_data(tail))
        bone.roll = float(rng.uniform(-math.pi, math.pi))
        k = parents[j]
        while k >= 0 and names[k] not in edit:
            k = parents[k]
        bone.parent = edit.get(names[k]) if k >= 0 else None
        edit[joint] = bone
    for half, child, parent in halves:  # split the parent's bone: the child now hangs off the unmapped half
        bone = armature.edit_bones.new(half)
        bone.head = tuple(to_data(0.5 * (heads[names.index(parent)] + heads[names.index(child)])))
        bone.tail = tuple(to_data(heads[names.index(child)]))
        bone.parent = edit[parent]
        edit[child].parent = bone
    bpy.ops.object.mode_set(mode="OBJECT")
    scene.freetalker.target = rig
    return rig


def mixamo_character(scene, **kwargs):
    """As Blender's FBX importer leaves a Mixamo character: Y-up centimetres under rotation X 90°, scale 0.01."""
    rig = build_character(scene, "Character", {j: f"mixamorig:{b}" for j, b in MIXAMO.items()}, 1.1,
                          to_data=lambda p: 100.0 * axes.vectors_to_ft(p), **kwargs)
    rig.rotation_euler = (math.pi / 2, 0.0, 0.0)
    rig.scale = (0.01, 0.01, 0.01)
    return rig


def rigify_character(scene):
    rig = build_character(scene, "RigifyGuy", RIGIFY, 0.9, halves=RIGIFY_HALVES)
    rig.rotation_euler = (0.0, 0.0, math.pi / 2)  # faces +X
    rig.location = (1.0, 2.0, 0.0)
    return rig


def tracked_errors(scene, rig, result, bones, scale, facing):
    """Per frame, the largest distance (m) between a tracked bone head and where the source puts it."""
    names = list(ft.smplx_skeleton().names)
    source = axes.vectors_to_blender(result["joints"])
    frames = range(0, len(source), max(1, len(source) // 24))
    errors = []
    for t in frames:
        scene.frame_set(scene.frame_start + t)
        at = {j: np.array(tuple(rig.matrix_world @ rig.pose.bones[bones[j]].head)) for j in ("pelvis",) + TRACKED}
        expected = {j: at["pelvis"] + scale * quat.rotate(facing, source[t, names.index(j)] - source[t, 0])
                    for j in TRACKED}
        errors.append(max(np.linalg.norm(at[j] - expected[j]) for j in TRACKED))
    return np.array(errors)


def generate_onto(scene):
    add_segment(scene, 1, 97, text="a person waves")   # 4 s at 24 fps
    request = generate.gather(scene, **FAST)
    result = generate.run(request)
    action = generate.apply(scene, request, result)
    return action, result


@pytest.mark.parametrize("kind", ["mixamo", "rigify"])
def test_an_a_pose_character_follows_the_generated_hands_and_feet(fresh_scene, kind):
    if kind == "mixamo":
        rig, bones, scale, facing = mixamo_character(fresh_scene), {j: f"mixamorig:{b}" for j, b in MIXAMO.items()}, \
            1.1, np.array([1.0, 0.0, 0.0, 0.0])
    else:
        rig, bones, scale, facing = rigify_character(fresh_scene), RIGIFY, 0.9, \
            quat.from_axis_angle([0.0, 0.0, 1.0], math.pi / 2)
    action, result = generate_onto(fresh_scene)
    assert rig.animation_data.action == action and not [o for o in bpy.data.objects if o.name.startswith("SMPLX")]
    assert json.loads(action["freetalker"])["bone_map"] == kind
    assert f"retargeted with the {kind} bone map" in fresh_scene.freetalker.last_report
    curves = compat.action_fcurves(action, compat.current_slot(rig))
    assert len(curves) == 4 * len(bones) + 3 and all(len(c.keyframe_points) == 96 for c in curves)
    errors = tracked_errors(fresh_scene, rig, result, bones, scale, facing)
    print(f"{kind}: hands and feet within {errors.max() * 1000:.3f} mm of the scaled source on {len(errors)} frames")
    assert len(errors) >= 20 and errors.max() < TOLERANCE_M


def test_a_rig_missing_required_bones_is_refused_naming_them(fresh_scene):
    mixamo_character(fresh_scene, skip=("left_elbow", "right_wrist"))
    add_segment(fresh_scene, 1, 97, text="waves")
    with pytest.raises(RuntimeError, match=r'the rig "Character" \(bone map mixamo\) has no bones for the SMPL-X '
                                           r"joints left_elbow \(LeftForeArm\), right_wrist \(RightHand\)"):
        bpy.ops.freetalker.generate()
    assert not bpy.data.actions


def test_the_bone_map_editor_fills_in_what_detection_misses_and_is_saved(fresh_scene, tmp_path):
    rig = mixamo_character(fresh_scene)
    rig.data.bones["mixamorig:LeftForeArm"].name = "elbow.L"  # a name no built-in map knows
    assert bpy.ops.freetalker.bone_map_fill() == {"FINISHED"}
    assert len(rig.freetalker_bone_map.pairs) == 21
    bpy.ops.freetalker.bone_pair_add()
    pair = rig.freetalker_bone_map.pairs[-1]
    pair.joint, pair.bone = "left_elbow", "elbow.L"
    path = tmp_path / "character.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(path))
    bpy.ops.wm.open_mainfile(filepath=str(path))
    scene = bpy.context.scene
    rig = scene.freetalker.target
    assert [(p.joint, p.bone) for p in rig.freetalker_bone_map.pairs][-1] == ("left_elbow", "elbow.L")
    action, _ = generate_onto(scene)
    assert "mixamo + 22 override(s)" in scene.freetalker.last_report
    assert any(c.data_path == 'pose.bones["elbow.L"].rotation_quaternion'
               for c in compat.action_fcurves(action, compat.current_slot(rig)))


def test_the_cli_keys_the_named_armature_without_an_smplx_rig(fresh_scene, tmp_path):
    mixamo_character(fresh_scene)
    scene_path, out = tmp_path / "scene.blend", tmp_path / "out.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_path))
    talk = tmp_path / "talk.json"
    talk.write_text(json.dumps({"fps": 24, "seed": 3, "segments": [{"start": 0.0, "end": 2.0, "text": "waves"}]}))
    done = run_blender(CLI, [talk, "--open", scene_path, "--target", "Character", "--save", out, *FAST_ARGS])
    assert done.returncode == 0, done.stderr[-2000:]
    assert "retargeted with the mixamo bone map" in done.stdout and "added the rig" not in done.stdout
    bpy.ops.wm.open_mainfile(filepath=str(out))
    assert [o.name for o in bpy.data.objects if o.type == "ARMATURE"] == ["Character"]
    assert bpy.data.objects["Character"].animation_data.action.name.startswith("FreeTalker ")
    wrong = run_blender(CLI, [talk, "--open", scene_path, "--target", "Nobody", *FAST_ARGS])
    assert wrong.returncode == 1
    assert ('freetalker: error: --target Nobody: "Nobody" is not in the scene (armatures here: Character)'
            in wrong.stderr)
