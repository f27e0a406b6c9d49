"""The one place where FreeTalker's frame meets Blender's (DESIGN §3).

FreeTalker (and SMPL-X) is Y up, the body faces +Z, the subject's left is +X. Blender is Z up with
-Y as "front". The map is a +90° rotation about X: (x, y, z)_ft → (x, −z, y)_blender. Every
conversion in the add-on goes through this module so the convention is written down exactly once.
"""
from __future__ import annotations

import math

import numpy as np

from . import quaternions as quat

# Rotation matrix that takes a FreeTalker vector to Blender: (x, y, z) → (x, −z, y).
FT_TO_BLENDER = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
# The same rotation as a (w, x, y, z) quaternion: +90° about X.
FT_TO_BLENDER_QUAT = np.array([math.cos(math.pi / 4), math.sin(math.pi / 4), 0.0, 0.0])


def vectors_to_blender(v) -> np.ndarray:
    """(..., 3) FreeTalker points or directions → Blender."""
    return np.asarray(v, dtype=float) @ FT_TO_BLENDER.T


def vectors_to_ft(v) -> np.ndarray:
    """(..., 3) Blender points or directions → FreeTalker."""
    return np.asarray(v, dtype=float) @ FT_TO_BLENDER


def rotations_to_blender(q) -> np.ndarray:
    """(..., 4) rotations expressed in FreeTalker axes → the same physical rotations in Blender axes.

    A rotation Q acting on FreeTalker vectors acts on Blender vectors as C·Q·C⁻¹.
    """
    return quat.multiply(quat.multiply(FT_TO_BLENDER_QUAT, q), quat.conjugate(FT_TO_BLENDER_QUAT))


def rotations_to_ft(q) -> np.ndarray:
    """Inverse of :func:`rotations_to_blender`."""
    return quat.multiply(quat.multiply(quat.conjugate(FT_TO_BLENDER_QUAT), q), FT_TO_BLENDER_QUAT)
