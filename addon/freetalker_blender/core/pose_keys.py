"""Keys as constraints (issue 19 §3): poses captured on the SMPL-X rig → the timeline's "keys"
(docs/TIMELINE.md), which the engine inpaints the motion around.

A pose key holds, for the bones it was taken from, the SMPL-X local rotations the outputs carry
(pose-bone quaternions through core/rig_pose.py's inverse) and, when the pelvis is among them, the
translation. The engine needs the pelvis's translation whenever its rotation is keyed, so the pelvis
always brings both.
"""
from __future__ import annotations

import json
import re

import numpy as np

from . import rig_pose

PELVIS = 0


def pose_key(joint_names, keyed, pose_quats, rest_quats, pelvis_location=None, scale: float = 1.0) -> dict:
    """One key's "rotations" (and "translation") for the joints `keyed` (indices into joint_names).

    pose_quats: (J, 4) the rig's pose-bone quaternions; rest_quats: (J, 4) their rest orientations;
    pelvis_location: the pelvis pose bone's location (needed when the pelvis is keyed)."""
    local = rig_pose.local_rotations(np.asarray(pose_quats, dtype=float)[None], rest_quats)[0]
    key = {"rotations": {joint_names[j]: [round(float(v), 8) for v in local[j]] for j in sorted(set(keyed))}}
    if PELVIS in keyed:
        if pelvis_location is None:
            raise ValueError("the pelvis is keyed without its location")
        translation = rig_pose.translation_from_locations(np.asarray(pelvis_location, dtype=float)[None],
                                                          rest_quats[PELVIS], scale)[0]
        key["translation"] = [round(float(v), 6) for v in translation]
    return key


def timeline_keys(stored, origin_frame: int) -> list:
    """Stored keys [(scene frame, JSON of pose_key())] → the timeline's "keys" (frames from 0 s)."""
    return [dict(json.loads(data), frame=int(frame - origin_frame)) for frame, data in sorted(stored)]


def describe(data: str) -> str:
    """"7 bones + root" — what a stored key holds, for the list."""
    key = json.loads(data)
    bones = len(key.get("rotations", {}))
    return f"{bones} bone{'s' if bones != 1 else ''}" + (" + root" if "translation" in key else "")


_BONE_CHANNEL = re.compile(r'^pose\.bones\["((?:[^"\\]|\\.)*)"\]\.(rotation_quaternion|rotation_euler|rotation_axis_angle|location)$')


def keyed_bones_by_frame(curves) -> dict:
    """[(data_path, [keyframe frames])] of an action's F-curves → {frame: {bone names keyed there}}: the
    frames an animator keyed, and which bones (rotation or location channels) each key holds."""
    frames = {}
    for path, keyed in curves:
        match = _BONE_CHANNEL.match(path)
        if match is None:
            continue
        bone = match.group(1).replace('\\"', '"')
        for frame in keyed:
            frames.setdefault(int(round(frame)), set()).add(bone)
    return dict(sorted(frames.items()))
