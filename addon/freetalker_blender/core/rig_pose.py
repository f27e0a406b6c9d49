"""FreeTalker local joint rotations and root translation ↔ Blender pose-bone channels.

FreeTalker rotations are SMPL-X parent-relative rotations in world-aligned joint frames (Y up).
A Blender pose bone's `rotation_quaternion` is relative to the bone's own rest orientation R (its
armature-space rest matrix), so for joint j with local rotation Q (and C = FT→Blender axes):

    B = R⁻¹ · (C·Q·C⁻¹) · R

gives the posed bone the world orientation C·G·C⁻¹·R, where G is the joint's FreeTalker world
rotation, for ANY bone roll or tail direction. The root bone stays at rest; the pelvis location is
the SMPL-X `trans` (pelvis = rest pelvis + trans) expressed in the pelvis bone's rest frame.
"""
from __future__ import annotations

import numpy as np

from . import axes
from . import quaternions as quat


def pose_rotations(local_rotations, bone_rest_quats) -> np.ndarray:
    """(T, J, 4) FreeTalker local rotations + (J, 4) armature-space bone rest orientations → (T, J, 4) pose quats.

    The result is made continuous over time per bone (no sign flips between frames).
    """
    rest = quat.normalize(np.asarray(bone_rest_quats, dtype=float))[None]
    in_blender_axes = axes.rotations_to_blender(local_rotations)
    pose = quat.multiply(quat.multiply(quat.conjugate(rest), in_blender_axes), rest)
    return quat.make_continuous(quat.normalize(pose), axis=0)


def local_rotations(pose_quats, bone_rest_quats) -> np.ndarray:
    """Inverse of :func:`pose_rotations`: pose-bone quaternions → FreeTalker local rotations."""
    rest = quat.normalize(np.asarray(bone_rest_quats, dtype=float))[None]
    in_blender_axes = quat.multiply(quat.multiply(rest, pose_quats), quat.conjugate(rest))
    return quat.normalize(axes.rotations_to_ft(in_blender_axes))


def pelvis_locations(translation, pelvis_rest_quat, scale: float = 1.0) -> np.ndarray:
    """(T, 3) SMPL-X `trans` (metres, FreeTalker axes) → the pelvis pose bone's `location` channels.

    `scale` is rig units per metre (1 for our rig; read from the rig, never guessed as ×100).
    """
    in_armature = scale * axes.vectors_to_blender(translation)
    return quat.rotate(quat.conjugate(np.asarray(pelvis_rest_quat, dtype=float)), in_armature)


def translation_from_locations(locations, pelvis_rest_quat, scale: float = 1.0) -> np.ndarray:
    """Inverse of :func:`pelvis_locations`."""
    in_armature = quat.rotate(np.asarray(pelvis_rest_quat, dtype=float), locations)
    return axes.vectors_to_ft(in_armature) / scale
