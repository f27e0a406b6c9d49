"""Writes motion channels into a new action in bulk, and reads an action's pose channels back."""
from __future__ import annotations

import numpy as np

from ..core import keyframe_arrays
from . import compat


def write_action(obj, name: str, channels):
    """A new action on `obj` holding `channels` (core.keyframe_arrays.Channel) → (action, slot); not assigned.

    One `keyframe_points.add` + two `foreach_set` calls per F-curve (co, interpolation).
    """
    action, slot, writer = compat.new_object_action(obj, name)
    try:
        for channel in channels:
            fcurve = writer.new_fcurve(channel.data_path, channel.index, channel.group)
            count = len(channel.co) // 2
            points = fcurve.keyframe_points
            points.add(count)
            points.foreach_set("co", channel.co)
            points.foreach_set("interpolation", np.full(count, keyframe_arrays.LINEAR, dtype=np.int32))
            fcurve.update()
    except Exception:
        import bpy
        bpy.data.actions.remove(action)
        raise
    return action, slot


def insert_keys_one_by_one(obj, bones, frames, rotations, pelvis_locations):
    """The per-key way (`keyframe_insert` per bone per frame), kept only for the benchmark's comparison."""
    for t, frame in enumerate(frames):
        for j, name in enumerate(bones):
            if name is None:
                continue
            pose_bone = obj.pose.bones[name]
            pose_bone.rotation_quaternion = rotations[t, j]
            pose_bone.keyframe_insert("rotation_quaternion", frame=float(frame), group=name)
            if j == 0:
                pose_bone.location = pelvis_locations[t]
                pose_bone.keyframe_insert("location", frame=float(frame), group=name)


def read_channels(action, slot, bones, frames):
    """Pose quaternions (T, J, 4) and pelvis locations (T, 3) of `action` sampled at `frames`.

    Bones without curves keep identity / zero, as Blender would show them.
    """
    frames = np.asarray(frames, dtype=float)
    rotations = np.zeros((len(frames), len(bones), 4))
    rotations[..., 0] = 1.0
    locations = np.zeros((len(frames), 3))
    column = {keyframe_arrays.bone_path(b, "rotation_quaternion"): j for j, b in enumerate(bones) if b is not None}
    pelvis_path = keyframe_arrays.bone_path(bones[0], "location") if bones and bones[0] else None
    for fcurve in compat.action_fcurves(action, slot):
        if fcurve.data_path in column:
            rotations[:, column[fcurve.data_path], fcurve.array_index] = _sample(fcurve, frames)
        elif fcurve.data_path == pelvis_path and fcurve.array_index < 3:
            locations[:, fcurve.array_index] = _sample(fcurve, frames)
    return rotations, locations


def _sample(fcurve, frames):
    points = fcurve.keyframe_points
    co = np.empty(2 * len(points), dtype=np.float32)
    points.foreach_get("co", co)
    key_frames, values = co[0::2], co[1::2]
    if len(key_frames) == len(frames) and np.allclose(key_frames, frames):
        return values.astype(float)  # one key per frame (our own actions): no evaluation needed
    return np.array([fcurve.evaluate(f) for f in frames])


def action_frame_range(action):
    start, end = action.frame_range
    return int(round(start)), int(round(end))
