"""Generated SMPL-X motion → pose channels of any humanoid armature (a Mixamo, Rigify, Unreal or BVH rig).

The source is the motion itself, not a posed proxy: D_j(t), the world rotation of SMPL-X joint j
relative to its rest (forward kinematics of the local rotations, in Blender axes), is the orientation
CHANGE a rig showing this motion gives bone j, whatever that bone's rest roll (core/rig_pose.py). For a
target bone b standing for joint j, with rest world orientation T_b:

    target_world_b(t) = O · D_j(t) · O⁻¹ · A_j · T_b

which is "source_world(t) · source_rest⁻¹ · target_rest" with two rest corrections, both fixed per rig:
- O, the facing: the rotation taking the SMPL-X body frame (left hip side, up the spine) onto the
  target's, so a character facing +Y, or imported Y-up with an object rotation, performs the motion in
  its own frame.
- A_j, the rest pose: the shortest rotation laying the target bone's rest direction (its joint → the
  joint it points at, SMPL-X's tail child) onto the SMPL-X rest direction, turned by O. An A-pose arm is
  lifted into SMPL-X's T-pose before the motion's change is applied, so arms and legs point where the
  source's do. A bone without a mapped child (a hand without fingers) takes its parent's A_j, so it
  keeps its rest angle to its parent.
Each world orientation becomes the bone's local pose quaternion given its parent's POSED orientation,
walking the target's hierarchy (Blender: posed_b = posed_parent · R_parent⁻¹ · R_b · pose_b); bones
the map leaves out stay at their rest pose relative to their parents.

The pelvis bone's head follows the SMPL-X pelvis: its rest head plus k · O · (SMPL-X `trans` in Blender
axes), where k is the target's leg length (hip → knee → ankle) over SMPL-X's, so a longer-legged
character strides further and its feet stay on the floor.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from . import axes, bone_map
from . import quaternions as quat

# Without these a body cannot be posed: the legs carry the root path and its scale, the arms the gestures.
REQUIRED_JOINTS = ("pelvis", "left_hip", "right_hip", "left_knee", "right_knee", "left_ankle", "right_ankle",
                   "neck", "left_shoulder", "right_shoulder", "left_elbow", "right_elbow", "left_wrist", "right_wrist")
LEGS = (("left_hip", "left_knee", "left_ankle"), ("right_hip", "right_knee", "right_ankle"))
IDENTITY = np.array([1.0, 0.0, 0.0, 0.0])


@dataclass
class TargetRig:
    """What the maths needs of an armature (bpy-free); bones in an order where parents come first."""
    bone_names: list
    bone_parents: list        # index into bone_names, −1 for a root bone
    rest_rotations: np.ndarray  # (B, 4) armature-space rest orientations (Blender's bone.matrix_local)
    rest_heads: np.ndarray    # (B, 3) armature-space rest heads
    object_matrix: np.ndarray  # (4, 4) the armature object's matrix_world
    joint_bones: list         # per SMPL-X joint: index into bone_names, or −1 (unmapped)


@dataclass
class Retargeted:
    rotations: np.ndarray     # (T, B, 4) local pose quaternions (identity on unmapped bones)
    pelvis_location: np.ndarray  # (T, 3) the pelvis bone's `location` channels
    leg_scale: float          # k: target leg length / SMPL-X leg length (world units per metre)


def source_world_rotations(local_rotations, parents) -> np.ndarray:
    """(T, J, 4) FreeTalker local rotations → world rotation changes from rest per joint, in Blender axes."""
    local = np.asarray(local_rotations, dtype=float)
    world = np.empty_like(local)
    for j, p in enumerate(parents):  # SMPL-X lists parents before their children
        world[:, j] = local[:, j] if p < 0 else quat.multiply(world[:, p], local[:, j])
    return quat.normalize(axes.rotations_to_blender(world))


def chain_children(joint_names, parents) -> list:
    """Per joint, the index of the joint its bone points at (core.bone_map.tail_child), or −1 for a leaf."""
    children = {j: [] for j in range(len(joint_names))}
    for j, p in enumerate(parents):
        if p >= 0:
            children[p].append(joint_names[j])
    out = []
    for j, name in enumerate(joint_names):
        child = bone_map.tail_child(name, children[j])
        out.append(joint_names.index(child) if child is not None else -1)
    return out


def body_frame(positions, joint_names) -> np.ndarray:
    """The body's orientation in a rest pose, as a quaternion: x = right hip → left hip, z = pelvis → neck
    (made perpendicular to x), y = z × x."""
    at = {name: np.asarray(positions[joint_names.index(name)], dtype=float)
          for name in ("pelvis", "left_hip", "right_hip", "neck")}
    across = at["left_hip"] - at["right_hip"]
    across /= np.linalg.norm(across)
    up = at["neck"] - at["pelvis"]
    up -= across * np.dot(up, across)
    up /= np.linalg.norm(up)
    return quat.from_matrix(np.stack([across, np.cross(up, across), up], axis=-1))


def leg_length(positions, joint_names, mapped=None) -> float:
    """Mean hip → knee → ankle length over the legs whose three joints are all present (`mapped`: bool per joint)."""
    lengths = []
    for chain in LEGS:
        index = [joint_names.index(name) for name in chain]
        if mapped is not None and not all(mapped[i] for i in index):
            continue
        points = np.asarray(positions, dtype=float)[index]
        lengths.append(float(np.sum(np.linalg.norm(np.diff(points, axis=0), axis=-1))))
    if not lengths:
        raise ValueError("no leg with a hip, knee and ankle to measure")
    return float(np.mean(lengths))


def rest_alignments(source_rest, target_rest, parents, children, mapped) -> np.ndarray:
    """(J, 4) A_j: the target's rest direction of joint j onto the source's (both (J, 3) world positions,
    the source's already turned into the target's facing); a joint without a mapped child takes its
    parent's."""
    alignment = np.tile(IDENTITY, (len(parents), 1))
    for j, p in enumerate(parents):
        child = children[j]
        if mapped[j] and child >= 0 and mapped[child]:
            alignment[j] = quat.between(target_rest[child] - target_rest[j], source_rest[child] - source_rest[j])
        elif p >= 0:
            alignment[j] = alignment[p]
    return alignment


def object_rotation(object_matrix) -> np.ndarray:
    """The rotation part of a 4×4 object matrix (its scale divided out) as a quaternion."""
    linear = np.asarray(object_matrix, dtype=float)[:3, :3]
    return quat.from_matrix(linear / np.linalg.norm(linear, axis=0, keepdims=True))


def to_world(object_matrix, points) -> np.ndarray:
    m = np.asarray(object_matrix, dtype=float)
    return np.asarray(points, dtype=float) @ m[:3, :3].T + m[:3, 3]


def to_armature(object_matrix, points) -> np.ndarray:
    return to_world(np.linalg.inv(np.asarray(object_matrix, dtype=float)), points)


def local_pose_rotations(rig: TargetRig, armature_rotations: dict, frames: int) -> np.ndarray:
    """(T, B, 4) pose quaternions that give bone b the armature-space orientation armature_rotations[b] (T, 4);
    bones not in the dict keep identity (their rest pose relative to their posed parent)."""
    rest = quat.normalize(np.asarray(rig.rest_rotations, dtype=float))
    posed = np.empty((frames, len(rig.bone_names), 4))
    pose = np.tile(IDENTITY, (frames, len(rig.bone_names), 1))
    for b, p in enumerate(rig.bone_parents):
        # The orientation bone b has with an identity pose: its parent's posed one times their rest offset.
        unposed = rest[b][None] if p < 0 else quat.multiply(posed[:, p], quat.multiply(quat.conjugate(rest[p]),
                                                                                       rest[b]))
        if b in armature_rotations:
            pose[:, b] = quat.multiply(quat.conjugate(unposed), armature_rotations[b])
            posed[:, b] = armature_rotations[b]
        else:
            posed[:, b] = unposed
    return quat.make_continuous(quat.normalize(pose), axis=0)


@dataclass
class Placement:
    """How SMPL-X's rest body sits on the rig in the world: rests in Blender axes, the turn between
    their facings, and the leg-length scale that the root path is multiplied by."""
    source_rest: np.ndarray   # (J, 3) SMPL-X rest, Blender axes, metres
    target_rest: np.ndarray   # (J, 3) the mapped joints' world positions (zeros where unmapped)
    facing: np.ndarray        # (4,) source facing → target facing, world
    scale: float
    mapped: np.ndarray        # (J,) bool


def placement(joint_names, source_rest, rig: TargetRig) -> Placement:
    mapped = np.asarray(rig.joint_bones) >= 0
    source_rest = axes.vectors_to_blender(source_rest)
    target_rest = np.zeros((len(joint_names), 3))
    target_rest[mapped] = to_world(rig.object_matrix, np.asarray(rig.rest_heads)[np.asarray(rig.joint_bones)[mapped]])
    facing = quat.multiply(body_frame(target_rest, joint_names), quat.conjugate(body_frame(source_rest, joint_names)))
    scale = leg_length(target_rest, joint_names, mapped) / leg_length(source_rest, joint_names)
    return Placement(source_rest, target_rest, facing, scale, mapped)


def talk_frame_mark(joint_names, source_rest, rig: TargetRig, world_point, world_front=None) -> dict:
    """A point in the world (and optionally a direction the body should face there) → the timeline's
    "arrive" keys in the talk's frame (docs/TIMELINE.md): the inverse of where retarget() puts the root
    path, so the pelvis of the retargeted body arrives over `world_point`."""
    place = placement(joint_names, source_rest, rig)
    pelvis = joint_names.index(bone_map.PELVIS)
    back = quat.conjugate(place.facing)
    offset = quat.rotate(back, np.asarray(world_point, dtype=float) - place.target_rest[pelvis]) / place.scale
    root = axes.vectors_to_ft(offset) + axes.vectors_to_ft(place.source_rest[pelvis])  # translation + rest pelvis
    mark = {"arrive": [round(float(root[0]), 4), round(float(root[2]), 4)], "arrive_in": "talk"}
    if world_front is not None:
        front = axes.vectors_to_ft(quat.rotate(back, np.asarray(world_front, dtype=float)))
        if math.hypot(front[0], front[2]) > 1e-6:
            mark["arrive_facing"] = round(math.degrees(math.atan2(front[0], front[2])), 3)
    return mark


def retarget(joint_names, parents, source_rest, local_rotations, translation, rig: TargetRig) -> Retargeted:
    """SMPL-X motion (rest (J, 3) and `trans` (T, 3) in FreeTalker metres, local rotations (T, J, 4))
    → `rig`'s pose channels."""
    place = placement(joint_names, source_rest, rig)
    mapped, source_rest, target_rest, facing = place.mapped, place.source_rest, place.target_rest, place.facing
    alignment = rest_alignments(quat.rotate(facing, source_rest), target_rest, parents,
                                chain_children(joint_names, parents), mapped)
    changes = source_world_rotations(local_rotations, parents)
    changes = quat.multiply(quat.multiply(facing, changes), quat.conjugate(facing))  # in the target's facing

    object_quat = object_rotation(rig.object_matrix)
    rest = quat.normalize(np.asarray(rig.rest_rotations, dtype=float))
    wanted = {}
    for j, b in enumerate(rig.joint_bones):
        if b >= 0:
            rest_world = quat.multiply(object_quat, rest[b])
            world = quat.multiply(changes[:, j], quat.multiply(alignment[j], rest_world))
            wanted[b] = quat.multiply(quat.conjugate(object_quat), world)
    rotations = local_pose_rotations(rig, wanted, len(changes))

    scale = place.scale
    pelvis = rig.joint_bones[joint_names.index(bone_map.PELVIS)]
    pelvis_world = target_rest[joint_names.index(bone_map.PELVIS)] + scale * quat.rotate(
        facing, axes.vectors_to_blender(translation))
    # The pelvis's ancestors stay at rest (no map drives a bone above the root), so its `location` is the
    # head's displacement in the bone's own rest frame.
    displacement = to_armature(rig.object_matrix, pelvis_world) - np.asarray(rig.rest_heads)[pelvis]
    location = quat.rotate(quat.conjugate(rest[pelvis]), displacement)
    return Retargeted(rotations, location, scale)
