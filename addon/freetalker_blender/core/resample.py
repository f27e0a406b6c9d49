"""Resample a motion to another frame rate: slerp for rotations, linear for translation (DESIGN §4: never decimate).

The native engine already generates at the timeline's fps; this is for motion that reaches the rig at
another rate (the scene's fps changed while a generation ran, or a file made at 20 or 30 fps).
Output length matches the native resampler: round(duration · fps) frames, sampled at i / fps.
"""
from __future__ import annotations

import numpy as np

from . import quaternions as quat


def resampled_length(frames: int, src_fps: float, dst_fps: float) -> int:
    return max(1, int(round(frames / src_fps * dst_fps)))


def resample(rotations, translation, src_fps: float, dst_fps: float):
    """(T, J, 4), (T, 3) at src_fps → (T', J, 4), (T', 3) at dst_fps."""
    if src_fps <= 0 or dst_fps <= 0:
        raise ValueError(f"frame rates must be positive, got {src_fps} → {dst_fps}")
    rotations = np.asarray(rotations, dtype=float)
    translation = np.asarray(translation, dtype=float)
    frames = len(rotations)
    if frames == 0 or abs(src_fps - dst_fps) < 1e-9:
        return rotations.copy(), translation.copy()
    out = resampled_length(frames, src_fps, dst_fps)
    position = np.minimum(np.arange(out) * (src_fps / dst_fps), frames - 1)  # in source frames
    lower = np.floor(position).astype(int)
    upper = np.minimum(lower + 1, frames - 1)
    t = position - lower
    rot = quat.slerp(rotations[lower], rotations[upper], t[:, None])
    trans = translation[lower] * (1.0 - t)[:, None] + translation[upper] * t[:, None]
    return rot, trans

