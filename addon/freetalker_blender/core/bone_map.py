"""Which armature bone drives which SMPL-X joint (the SMPL-X add-ons' naming contract, anchors.md A3/B6).

Bone names equal the SMPL-X joint names, under a `root` bone above `pelvis`. The eyes are named
`left_eye_smplhf` / `right_eye_smplhf` by the MPI add-on and `left_eye` / `right_eye` by Meshcapade's,
so both are accepted. Any armature whose bones carry these names can be the target.
"""
from __future__ import annotations

ROOT_BONE = "root"
PELVIS = "pelvis"
RIG_OBJECT_NAME = "SMPLX-neutral"       # the SMPL-X add-ons' armature name, so their meshes can be parented
PROXY_OBJECT_NAME = "SMPLX-proxy-neutral"  # not "SMPLX-mesh-…": it is not the licensed SMPL-X mesh

ALIASES = {
    "left_eye_smplhf": ("left_eye",),
    "right_eye_smplhf": ("right_eye",),
}

# Where a bone's tail points when its joint has several children (the spine, not a hip, continues
# the pelvis; the middle finger, not the thumb, continues the wrist).
TAIL_CHILD = {
    "pelvis": "spine1",
    "spine3": "neck",
    "neck": "head",
    "left_wrist": "left_middle1",
    "right_wrist": "right_middle1",
    "head": None,  # jaw and eyes hang off the head; its tail goes up instead
}


def map_joints_to_bones(joint_names, bone_names) -> list:
    """For each SMPL-X joint, the bone driving it (exact name, then alias, then case-insensitive), or None."""
    bones = list(bone_names)
    exact = set(bones)
    lowered = {b.lower(): b for b in bones}
    mapping = []
    for joint in joint_names:
        found = None
        for candidate in (joint,) + ALIASES.get(joint, ()):
            if candidate in exact:
                found = candidate
                break
            if candidate.lower() in lowered:
                found = lowered[candidate.lower()]
                break
        mapping.append(found)
    return mapping


def missing_joints(joint_names, mapping) -> list:
    return [j for j, b in zip(joint_names, mapping) if b is None]


def is_smplx_rig(joint_names, bone_names, required: float = 0.9) -> bool:
    """True when the pelvis and nearly all SMPL-X joints have bones (hands-free rigs still qualify at 0.4)."""
    mapping = map_joints_to_bones(joint_names, bone_names)
    if mapping[joint_names.index(PELVIS)] is None:
        return False
    return sum(b is not None for b in mapping) >= required * len(joint_names)


def tail_child(joint: str, children: list):
    """The child joint a bone's tail points at, or None for a leaf (tail continues its parent's direction)."""
    if joint in TAIL_CHILD:
        return TAIL_CHILD[joint]
    return children[0] if len(children) == 1 else None
