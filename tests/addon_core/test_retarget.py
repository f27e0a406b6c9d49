"""Retargeting onto a foreign armature (core/retarget.py), checked against Blender's composition rule in numpy.

The target is built from the SMPL-X skeleton scaled by 1.25, its arms lowered 45° into an A-pose, with
random bone rolls, an extra unmapped bone inside each upper arm (as Rigify's twist halves), an unmapped
root above the pelvis, in centimetres under an object matrix that scales by 0.01 and turns the character
to face +X. Posed the way Blender poses it, its joints must follow the source's: relative to the pelvis,
scaled by the leg ratio and turned into the character's facing.
"""
import math

import numpy as np
import pytest

from conftest import ROOT
from freetalker_blender.core import axes, bone_map_files, quaternions as quat, retarget

SCALE = 1.25
A_POSE_DEGREES = 45.0
MIXAMO_NAMES = {  # the 22 body joints under Mixamo's names, with the FBX importer's prefix
    "pelvis": "Hips", "left_hip": "LeftUpLeg", "right_hip": "RightUpLeg", "spine1": "Spine", "left_knee": "LeftLeg",
    "right_knee": "RightLeg", "spine2": "Spine1", "left_ankle": "LeftFoot", "right_ankle": "RightFoot",
    "spine3": "Spine2", "left_foot": "LeftToeBase", "right_foot": "RightToeBase", "neck": "Neck",
    "left_collar": "LeftShoulder", "right_collar": "RightShoulder", "head": "Head", "left_shoulder": "LeftArm",
    "right_shoulder": "RightArm", "left_elbow": "LeftForeArm", "right_elbow": "RightForeArm",
    "left_wrist": "LeftHand", "right_wrist": "RightHand"}


@pytest.fixture(scope="module")
def skeleton(ft):
    s = ft.smplx_skeleton()
    return list(s.names), [int(p) for p in s.parents], np.asarray(s.rest, dtype=float)


def a_pose(names, parents, heads):
    """Blender-axes joint positions with both arms turned 45° down about the forward axis at the shoulder."""
    heads = heads.copy()
    for side, sign in (("left", -1.0), ("right", 1.0)):
        shoulder = names.index(f"{side}_shoulder")
        turn = quat.from_axis_angle([0.0, 1.0, 0.0], sign * math.radians(A_POSE_DEGREES))
        for j in range(len(names)):
            k = j
            while k >= 0 and k != shoulder:
                k = parents[k]
            if k == shoulder and j != shoulder:
                heads[j] = heads[shoulder] + quat.rotate(turn, heads[j] - heads[shoulder])
    return heads


def build_target(names, parents, rest, rng):
    """(TargetRig, object facing quaternion, bone → SMPL-X joint) for the Mixamo-named A-pose character."""
    heads_m = a_pose(names, parents, SCALE * axes.vectors_to_blender(rest))
    facing = quat.from_axis_angle([0.0, 0.0, 1.0], math.pi / 2)   # the character faces +X
    matrix = np.eye(4)
    matrix[:3, :3] = 0.01 * quat.to_matrix(facing)                 # centimetres in the armature
    matrix[:3, 3] = (2.0, -1.0, 0.0)
    to_armature = lambda p: 100.0 * p  # noqa: E731  (the object matrix turns and scales it into the world)
    bone_names, bone_parents, bone_heads, joint_of = ["root"], [-1], [to_armature(np.zeros(3))], {}
    index = {}
    for j, joint in enumerate(names[:22]):
        parent = index.get(names[parents[j]], 0) if parents[j] >= 0 else 0
        if joint in ("left_elbow", "right_elbow"):  # an unmapped half bone between the upper arm and forearm
            shoulder = names.index(joint.replace("elbow", "shoulder"))
            bone_names.append(f"{joint}_twist")
            bone_parents.append(parent)
            bone_heads.append(to_armature(0.5 * (heads_m[shoulder] + heads_m[j])))
            parent = len(bone_names) - 1
        index[joint] = len(bone_names)
        joint_of[f"mixamorig:{MIXAMO_NAMES[joint]}"] = joint
        bone_names.append(f"mixamorig:{MIXAMO_NAMES[joint]}")
        bone_parents.append(parent)
        bone_heads.append(to_armature(heads_m[j]))
    rolls = quat.normalize(rng.normal(size=(len(bone_names), 4)))  # any bone orientation at all
    joint_bones = [index.get(joint, -1) for joint in names]
    rig = retarget.TargetRig(bone_names, bone_parents, rolls, np.array(bone_heads), matrix, joint_bones)
    return rig, facing


def blender_heads(rig, pose, pelvis_location):
    """Bone heads in world space as Blender poses them: posed_b = posed_p · R_p⁻¹ · R_b · pose_b,
    head_b = head_p + (posed_p · R_p⁻¹)(h_b + R_b · location_b − h_p)."""
    T, B = pose.shape[:2]
    rest, heads = rig.rest_rotations, rig.rest_heads
    pelvis = rig.joint_bones[0]
    posed, out = np.zeros((T, B, 4)), np.zeros((T, B, 3))
    for b, p in enumerate(rig.bone_parents):
        local = heads[b] + (quat.rotate(rest[b], pelvis_location) if b == pelvis else 0.0)
        if p < 0:
            posed[:, b], out[:, b] = quat.multiply(rest[b], pose[:, b]), local
        else:
            carry = quat.multiply(posed[:, p], quat.conjugate(rest[p]))
            posed[:, b] = quat.multiply(quat.multiply(carry, rest[b]), pose[:, b])
            out[:, b] = out[:, p] + quat.rotate(carry, local - heads[p])
    return retarget.to_world(rig.object_matrix, out)


def source_positions(parents, rest, local, translation):
    """SMPL-X forward kinematics in FreeTalker axes, then Blender's."""
    T, J = local.shape[:2]
    world, pos = np.zeros((T, J, 4)), np.zeros((T, J, 3))
    for j, p in enumerate(parents):
        if p < 0:
            world[:, j], pos[:, j] = local[:, j], rest[j] + translation
        else:
            world[:, j] = quat.multiply(world[:, p], local[:, j])
            pos[:, j] = pos[:, p] + quat.rotate(world[:, p], rest[j] - rest[p])
    return axes.vectors_to_blender(pos)


def random_motion(rng, frames, joints):
    axis = rng.normal(size=(frames, joints, 3))
    local = quat.from_axis_angle(axis, rng.uniform(0.0, 1.2, size=(frames, joints)))
    translation = rng.normal(scale=0.3, size=(frames, 3))
    return local, translation


def test_the_a_pose_character_follows_the_source_joints_scaled_in_its_own_facing(skeleton):
    names, parents, rest = skeleton
    rng = np.random.default_rng(7)
    rig, facing = build_target(names, parents, rest, rng)
    local, translation = random_motion(rng, 30, len(names))
    result = retarget.retarget(names, parents, rest, local, translation, rig)
    assert result.leg_scale == pytest.approx(SCALE, rel=1e-9)

    target = blender_heads(rig, result.rotations, result.pelvis_location)
    source = source_positions(parents, rest, local, translation)
    body = [j for j in range(22)]
    target_joints = target[:, [rig.joint_bones[j] for j in body]]
    expected = target_joints[:, :1] + SCALE * quat.rotate(facing, source[:, body] - source[:, :1])
    assert np.abs(target_joints - expected).max() < 1e-9
    # The pelvis itself travels the scaled `trans`, turned into the character's facing.
    rest_pelvis = retarget.to_world(rig.object_matrix, rig.rest_heads[rig.joint_bones[0]])
    travelled = target_joints[:, 0] - rest_pelvis
    assert np.abs(travelled - SCALE * quat.rotate(facing, axes.vectors_to_blender(translation))).max() < 1e-9


def test_at_the_smplx_rest_pose_the_a_pose_arms_are_lifted_into_a_t_pose(skeleton):
    names, parents, rest = skeleton
    rig, facing = build_target(names, parents, rest, np.random.default_rng(3))
    identity = np.tile([1.0, 0.0, 0.0, 0.0], (1, len(names), 1))
    result = retarget.retarget(names, parents, rest, identity, np.zeros((1, 3)), rig)
    heads = blender_heads(rig, result.rotations, result.pelvis_location)[0]
    wrist, shoulder = (heads[rig.joint_bones[names.index(n)]] for n in ("left_wrist", "left_shoulder"))
    smplx = axes.vectors_to_blender(rest)
    expected = SCALE * quat.rotate(facing, smplx[names.index("left_wrist")] - smplx[names.index("left_shoulder")])
    assert np.allclose(wrist - shoulder, expected, atol=1e-9)


def test_unmapped_bones_keep_an_identity_pose(skeleton):
    names, parents, rest = skeleton
    rng = np.random.default_rng(1)
    rig, _ = build_target(names, parents, rest, rng)
    local, translation = random_motion(rng, 5, len(names))
    rotations = retarget.retarget(names, parents, rest, local, translation, rig).rotations
    for b, name in enumerate(rig.bone_names):
        if b not in rig.joint_bones:
            assert np.allclose(rotations[:, b], [1.0, 0.0, 0.0, 0.0]), name


def test_shortest_arc_and_matrix_conversions():
    rng = np.random.default_rng(0)
    u, v = rng.normal(size=(20, 3)), rng.normal(size=(20, 3))
    turned = quat.rotate(quat.between(u, v), u)
    assert np.allclose(turned / np.linalg.norm(turned, axis=-1, keepdims=True),
                       v / np.linalg.norm(v, axis=-1, keepdims=True))
    assert np.allclose(quat.rotate(quat.between([0, 0, 1], [0, 0, -1]), [0, 0, 1]), [0, 0, -1])
    q = quat.normalize(rng.normal(size=(20, 4)))
    back = quat.from_matrix(quat.to_matrix(q))
    assert np.allclose(np.abs(np.sum(back * q, axis=-1)), 1.0)


# ---- bone maps: the shipped files, detection, overrides ----

@pytest.fixture(scope="module")
def maps(skeleton):
    return bone_map_files.load_folder(f"{ROOT}/assets/bone_maps", skeleton[0])


RIGS = {
    "mixamo": ["mixamorig:" + n for n in MIXAMO_NAMES.values()] + ["mixamorig:LeftHandIndex1"],
    "rigify": ["root", "DEF-spine", "DEF-spine.001", "DEF-spine.002", "DEF-spine.003", "DEF-spine.004",
               "DEF-spine.005", "DEF-spine.006", "DEF-pelvis.L", "DEF-pelvis.R"]
              + [f"DEF-{b}.{s}" for s in "LR" for b in ("thigh", "shin", "foot", "toe", "shoulder", "upper_arm",
                                                         "forearm", "hand", "f_index.01")]
              + [f"DEF-{b}.{s}.001" for s in "LR" for b in ("thigh", "shin", "upper_arm", "forearm")],
    "unreal": ["root", "pelvis", "spine_01", "spine_02", "spine_03", "spine_04", "spine_05", "neck_01", "neck_02",
               "head"] + [f"{b}_{s}" for s in "lr" for b in ("thigh", "calf", "foot", "ball", "clavicle", "upperarm",
                                                            "lowerarm", "hand", "upperarm_twist_01", "index_01")],
}


@pytest.mark.parametrize("expected", sorted(RIGS))
def test_detection_picks_the_map_written_for_the_rig(maps, skeleton, expected):
    names = skeleton[0]
    chosen = bone_map_files.choose(maps, names, RIGS[expected])
    assert chosen.map_name == expected
    assert chosen.body_joints() == 22
    assert bone_map_files.missing(chosen, names, retarget.REQUIRED_JOINTS) == []


def test_unreal_spines_of_both_generations(maps, skeleton):
    names = skeleton[0]
    ue5 = bone_map_files.choose(maps, names, RIGS["unreal"])
    assert [ue5.bones[names.index(j)] for j in ("spine1", "spine2", "spine3")] == ["spine_01", "spine_03", "spine_05"]
    ue4 = bone_map_files.choose(maps, names, [b for b in RIGS["unreal"] if b not in ("spine_04", "spine_05")])
    assert [ue4.bones[names.index(j)] for j in ("spine1", "spine2", "spine3")] == ["spine_01", "spine_02", "spine_03"]


def test_smplx_names_pick_the_identity_map(maps, skeleton):
    assert bone_map_files.choose(maps, skeleton[0], skeleton[0]).map_name == "smplx"


def test_overrides_replace_detected_bones_and_missing_joints_are_listed(maps, skeleton):
    names = skeleton[0]
    bones = [b for b in RIGS["mixamo"] if b != "mixamorig:LeftForeArm"] + ["Elbow.L"]
    chosen = bone_map_files.choose(maps, names, bones)
    assert bone_map_files.missing(chosen, names, retarget.REQUIRED_JOINTS) == ["left_elbow"]
    fixed = bone_map_files.with_overrides(chosen, names, bones, [("left_elbow", "Elbow.L"), ("neck", "")])
    assert fixed.bones[names.index("left_elbow")] == "Elbow.L"
    assert bone_map_files.missing(fixed, names, retarget.REQUIRED_JOINTS) == ["neck"]
    assert fixed.map_name == "mixamo + 2 override(s)"
    with pytest.raises(ValueError, match="no such bone"):
        bone_map_files.with_overrides(chosen, names, bones, [("left_elbow", "Nope")])
    with pytest.raises(ValueError, match="not an SMPL-X joint"):
        bone_map_files.with_overrides(chosen, names, bones, [("elbow", "Elbow.L")])


def test_map_file_errors_name_the_file_and_line(skeleton):
    names = skeleton[0]
    with pytest.raises(bone_map_files.BoneMapError, match=r"m.txt:2: 'hips' is not an SMPL-X joint"):
        bone_map_files.parse("pelvis Hips\nhips X\n", "m.txt", names)
    with pytest.raises(bone_map_files.BoneMapError, match=r"m.txt:1: 'pelvis' has no source bone"):
        bone_map_files.parse("pelvis   # nothing\n", "m.txt", names)
    with pytest.raises(bone_map_files.BoneMapError, match=r"m.txt:3: 'pelvis' is mapped twice"):
        bone_map_files.parse("pelvis A\n\npelvis B\n", "m.txt", names)


def test_first_untaken_alias_wins_case_and_prefix_free(skeleton):
    names = skeleton[0]
    bone_map = bone_map_files.parse("left_collar LeftCollar LeftShoulder\nleft_shoulder LeftArm LeftShoulder\n",
                                    "cmu-like", names)
    resolved = bone_map_files.resolve(bone_map, names, ["rig:leftshoulder", "rig:LeftElbow"])
    assert resolved.bones[names.index("left_collar")] == "rig:leftshoulder"
    assert resolved.bones[names.index("left_shoulder")] is None
