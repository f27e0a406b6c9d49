"""Motion arrays → one flat (frame, value) array per F-curve, ready for `keyframe_points.foreach_set('co', …)`.

Writing keys in bulk (`keyframe_points.add(n)` + `foreach_set`, as glTF-Blender-IO's importer does)
is what makes long clips fast: one call per F-curve instead of one `keyframe_insert` per bone per frame.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

LINEAR = 1  # index of 'LINEAR' in Blender's keyframe interpolation enum (CONSTANT, LINEAR, BEZIER, …)


@dataclass
class Channel:
    data_path: str
    index: int
    group: str           # the action group (Blender's per-bone channel folder)
    co: np.ndarray       # (2·T,) float32: frame0, value0, frame1, value1, …


def bone_path(bone: str, prop: str) -> str:
    """`pose.bones["name"].prop`, with the name escaped as Blender's RNA paths expect."""
    escaped = bone.replace("\\", "\\\\").replace('"', '\\"')
    return f'pose.bones["{escaped}"].{prop}'


def interleave(frames, values) -> np.ndarray:
    co = np.empty(2 * len(frames), dtype=np.float32)
    co[0::2] = frames
    co[1::2] = values
    return co


def pose_channels(frames, bones, rotations, pelvis_bone=None, locations=None) -> list:
    """Channels for (T, J, 4) pose quaternions on `bones` (None entries skipped) and optional pelvis locations.

    Four rotation_quaternion curves per bone (w, x, y, z) and three location curves for the pelvis.
    """
    frames = np.asarray(frames, dtype=np.float64)
    rotations = np.asarray(rotations)
    if rotations.shape[0] != len(frames):
        raise ValueError(f"{rotations.shape[0]} rotation frames for {len(frames)} key frames")
    channels = []
    if pelvis_bone is not None and locations is not None:
        for axis in range(3):
            channels.append(Channel(bone_path(pelvis_bone, "location"), axis, pelvis_bone,
                                    interleave(frames, locations[:, axis])))
    for joint, bone in enumerate(bones):
        if bone is None:
            continue
        for component in range(4):
            channels.append(Channel(bone_path(bone, "rotation_quaternion"), component, bone,
                                    interleave(frames, rotations[:, joint, component])))
    return channels


def key_frames(first_frame: int, count: int) -> np.ndarray:
    """Scene frames of `count` motion frames starting at `first_frame` (frame i of the motion → first + i)."""
    return first_frame + np.arange(count, dtype=np.float64)
