"""Keep My Keys (issue 19 §3) in the add-on: Keep This Pose stores the SMPL-X rig's pose at the current
frame; the next Generate hits it there — the rig's hand within 3 cm of where the kept pose had it — and
a key of the selected bones fixes only those."""
import json

import bpy
import numpy as np
from mathutils import Quaternion

from conftest import add_segment
from freetalker_blender.blender import compat, generate

WALK = dict(steps=10, method="ddim", threads=1)
KEY_FRAME = 49  # 2.0 s after the scene's frame 1 at 24 fps


def waving_take(scene):
    bpy.ops.freetalker.add_rig()
    scene.frame_start = 1
    add_segment(scene, 1, 97, text="a person waves with the right hand")
    generate.generate_now(scene, **WALK)
    return scene.freetalker.target


def raise_arm(rig):
    """A pose the take does not have: the right arm up and out, the elbow bent."""
    rig.pose.bones["right_shoulder"].rotation_quaternion = Quaternion((0.0, 1.0, 0.0), 1.2) @ Quaternion((0, 0, 1), 0.9)
    rig.pose.bones["right_elbow"].rotation_quaternion = Quaternion((0.0, 1.0, 0.0), 1.0)
    bpy.context.view_layer.update()


def world_head(rig, bone):
    return np.array(tuple(rig.matrix_world @ rig.pose.bones[bone].head))


def test_a_kept_pose_is_hit_by_the_next_take(fresh_scene):
    rig = waving_take(fresh_scene)
    fresh_scene.frame_set(KEY_FRAME)
    raise_arm(rig)
    wanted = world_head(rig, "right_wrist")
    assert bpy.ops.freetalker.key_pose() == {"FINISHED"}
    (key,) = fresh_scene.freetalker.pose_keys
    assert key.frame == KEY_FRAME and "translation" in json.loads(key.data)  # no selection: the whole pose
    generate.generate_now(fresh_scene, **WALK)
    fresh_scene.frame_set(KEY_FRAME)
    got = world_head(rig, "right_wrist")
    print(f"right wrist {got} kept at {wanted}: {np.linalg.norm(got - wanted) * 100:.2f} cm")
    assert np.linalg.norm(got - wanted) < 0.03
    fresh_scene.frame_set(KEY_FRAME - 12)  # half a second earlier the take moves on its own
    assert np.linalg.norm(world_head(rig, "right_wrist") - wanted) > 0.03


def test_keys_of_the_selected_bones_fix_only_those(fresh_scene):
    rig = waving_take(fresh_scene)
    fresh_scene.frame_set(KEY_FRAME)
    raise_arm(rig)
    wanted = {b: tuple(rig.pose.bones[b].rotation_quaternion) for b in ("right_shoulder", "right_elbow")}
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode="POSE")
    for bone in rig.pose.bones:
        compat.select_bone(bone, bone.name in wanted)
    assert bpy.ops.freetalker.key_pose() == {"FINISHED"}
    bpy.ops.object.mode_set(mode="OBJECT")
    data = json.loads(fresh_scene.freetalker.pose_keys[0].data)
    assert sorted(data["rotations"]) == ["right_elbow", "right_shoulder"] and "translation" not in data
    generate.generate_now(fresh_scene, **WALK)
    fresh_scene.frame_set(KEY_FRAME)
    for bone, q in wanted.items():
        angle = rig.pose.bones[bone].rotation_quaternion.rotation_difference(Quaternion(q)).angle
        assert min(angle, 2 * np.pi - angle) < 0.01, bone
    fresh_scene.freetalker.keep_keys = False  # off: the model's own pose again
    generate.generate_now(fresh_scene, **WALK)
    fresh_scene.frame_set(KEY_FRAME)
    angle = rig.pose.bones["right_elbow"].rotation_quaternion.rotation_difference(Quaternion(wanted["right_elbow"])).angle
    assert min(angle, 2 * np.pi - angle) > 0.1


def test_the_animators_own_keyframes_become_kept_poses(fresh_scene):
    """Keyframes inserted on the rig (its own action, not a take) → one kept pose per keyed frame, with
    the bones keyed there; the next take hits them."""
    bpy.ops.freetalker.add_rig()
    fresh_scene.frame_start = 1
    add_segment(fresh_scene, 1, 97, text="a person waves with the right hand")
    rig = fresh_scene.freetalker.target
    assert not bpy.ops.freetalker.keys_from_action.poll()  # no action of the animator's yet
    raise_arm(rig)
    for bone in ("right_shoulder", "right_elbow"):
        rig.pose.bones[bone].keyframe_insert("rotation_quaternion", frame=KEY_FRAME)
    rig.pose.bones["right_elbow"].keyframe_insert("rotation_quaternion", frame=20)
    wanted = tuple(rig.pose.bones["right_elbow"].rotation_quaternion)
    assert bpy.ops.freetalker.keys_from_action() == {"FINISHED"}
    kept = {k.frame: sorted(json.loads(k.data)["rotations"]) for k in fresh_scene.freetalker.pose_keys}
    assert kept == {20: ["right_elbow"], KEY_FRAME: ["right_elbow", "right_shoulder"]}
    generate.generate_now(fresh_scene, **WALK)
    assert not bpy.ops.freetalker.keys_from_action.poll()  # the rig now plays the take
    fresh_scene.frame_set(KEY_FRAME)
    angle = rig.pose.bones["right_elbow"].rotation_quaternion.rotation_difference(Quaternion(wanted)).angle
    assert min(angle, 2 * np.pi - angle) < 0.01
