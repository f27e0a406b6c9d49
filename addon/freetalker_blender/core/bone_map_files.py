"""Bone map files (assets/bone_maps/*.txt) read against an armature's bone names, and the automatic choice.

The format is the native BVH converter's (docs/DATASETS.md "Bone maps", native data/bone_map.h), so one
set of files serves both: one SMPL-X joint per line, then the source bone names that may stand for it,
in order of preference; `#` starts a comment. The first name present and not taken by an earlier line
wins; names compare case-insensitively and without a `namespace:` prefix (Mixamo's `mixamorig:`).

Choosing among the built-in maps: the map that finds the most SMPL-X body joints wins, then the most
joints in all, then the one whose own entries the armature resolves most completely (the map written for
that rig), then the name. User overrides (joint → bone pairs) are laid over the chosen map.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field

BODY_JOINTS = 22  # SMPL-X's first 22 joints are the body (pelvis … wrists); the rest are jaw, eyes, fingers
MAP_SUFFIX = ".txt"


class BoneMapError(ValueError):
    """A bone map file that breaks the format; the message names the file and line."""


@dataclass
class BoneMap:
    name: str
    entries: list = field(default_factory=list)  # [(smplx_joint, (alias, ...))], in file order


@dataclass
class Resolution:
    """One map applied to one armature."""
    map_name: str
    bones: list               # per SMPL-X joint (skeleton order): the armature's bone name, or None
    entries_resolved: int
    entries: int

    def body_joints(self) -> int:
        return sum(b is not None for b in self.bones[:BODY_JOINTS])

    def joints(self) -> int:
        return sum(b is not None for b in self.bones)

    def ranking(self):
        """Higher is better: body joints, then all joints, then how completely the map's own entries resolve."""
        return (self.body_joints(), self.joints(), self.entries_resolved / max(self.entries, 1))


def normalised_name(name: str) -> str:
    """"mixamorig:LeftArm" → "leftarm": rigs exported by different tools differ in case and prefixes."""
    return name.rsplit(":", 1)[-1].lower()


def parse(text: str, label: str, joint_names) -> BoneMap:
    """The map in `text`; BoneMapError naming `label:line` for unknown joints, missing names or duplicates."""
    known = set(joint_names)
    stem = os.path.basename(label)
    bone_map = BoneMap(stem[:-len(MAP_SUFFIX)] if stem.endswith(MAP_SUFFIX) else stem)
    seen = set()
    for number, line in enumerate(text.splitlines(), start=1):
        words = line.split("#", 1)[0].split()
        if not words:
            continue
        joint, aliases = words[0], tuple(words[1:])
        where = f"{label}:{number}"
        if joint not in known:
            raise BoneMapError(f"{where}: '{joint}' is not an SMPL-X joint name")
        if not aliases:
            raise BoneMapError(f"{where}: '{joint}' has no source bone name after it")
        if joint in seen:
            raise BoneMapError(f"{where}: '{joint}' is mapped twice")
        seen.add(joint)
        bone_map.entries.append((joint, aliases))
    if not bone_map.entries:
        raise BoneMapError(f"{label}: bone map has no entries")
    return bone_map


def load_folder(folder: str, joint_names) -> list:
    """Every `*.txt` map in `folder`, sorted by name."""
    maps = []
    for file_name in sorted(os.listdir(folder)):
        if file_name.endswith(MAP_SUFFIX):
            path = os.path.join(folder, file_name)
            with open(path, encoding="utf-8") as f:
                maps.append(parse(f.read(), path, joint_names))
    return maps


def resolve(bone_map: BoneMap, joint_names, bone_names) -> Resolution:
    """Which armature bone each SMPL-X joint gets under `bone_map` (first alias present and untaken)."""
    by_name = {}
    for bone in bone_names:
        by_name.setdefault(normalised_name(bone), bone)
    index = {joint: j for j, joint in enumerate(joint_names)}
    bones = [None] * len(joint_names)
    taken = set()
    resolved = 0
    for joint, aliases in bone_map.entries:
        for alias in aliases:
            bone = by_name.get(normalised_name(alias))
            if bone is not None and bone not in taken:
                bones[index[joint]] = bone
                taken.add(bone)
                resolved += 1
                break
    return Resolution(bone_map.name, bones, resolved, len(bone_map.entries))


def choose(maps, joint_names, bone_names):
    """The best Resolution of `maps` on these bones, or None when no map finds a single bone."""
    best = None
    for bone_map in maps:
        candidate = resolve(bone_map, joint_names, bone_names)
        if candidate.joints() == 0:
            continue
        if best is None or candidate.ranking() > best.ranking():  # strictly better: ties keep the earlier name
            best = candidate
    return best


def with_overrides(resolution, joint_names, bone_names, overrides) -> Resolution:
    """`overrides` ((joint, bone) pairs; bone "" = leave the joint unmapped) laid over `resolution` (may be None).

    ValueError naming the pair when a joint is not SMPL-X's or a bone is not the armature's.
    """
    bones = list(resolution.bones) if resolution is not None else [None] * len(joint_names)
    index = {joint: j for j, joint in enumerate(joint_names)}
    present = set(bone_names)
    for joint, bone in overrides:
        if joint not in index:
            raise ValueError(f"bone map override: '{joint}' is not an SMPL-X joint name")
        if bone and bone not in present:
            raise ValueError(f"bone map override: {joint} → '{bone}': the armature has no such bone")
        for j, other in enumerate(bones):  # a bone drives one joint: an override takes it from the detected one
            if bone and other == bone:
                bones[j] = None
        bones[index[joint]] = bone or None
    name = "override" if resolution is None else f"{resolution.map_name} + {len(overrides)} override(s)"
    resolved = resolution.entries_resolved if resolution is not None else 0
    entries = resolution.entries if resolution is not None else len(overrides)
    return Resolution(name, bones, resolved, entries)


def missing(resolution: Resolution, joint_names, required) -> list:
    """The `required` SMPL-X joints that `resolution` leaves without a bone."""
    mapped = {joint for joint, bone in zip(joint_names, resolution.bones) if bone is not None}
    return [joint for joint in required if joint not in mapped]


def expected_names(bone_map: BoneMap, joints) -> dict:
    """joint → the bone names `bone_map` looks for (to say what a rig lacks)."""
    aliases = dict(bone_map.entries)
    return {joint: aliases.get(joint, ()) for joint in joints}
