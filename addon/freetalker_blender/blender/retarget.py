"""Which bones of the target armature stand for the SMPL-X joints, and the retargeted keys for them.

An armature whose bone names are SMPL-X's (our rig, the SMPL-X add-ons') is keyed directly
(core/rig_pose.py: its rest pose is SMPL-X's). Any other humanoid armature is retargeted
(core/retarget.py): its bone map is the built-in map (assets/bone_maps/, the native BVH converter's
files) that finds the most of its bones, with the user's pairs from the Bone Map editor
(`object.freetalker_bone_map`, saved in the .blend) laid over it.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

import mathutils
import numpy as np

from ..core import bone_map, bone_map_files, keyframe_arrays, retarget as retarget_maths

DIRECT = "SMPL-X names"  # the map name reported when the bones carry SMPL-X's own names
LISTED_BONES = 6         # how many of an unknown armature's bone names an error message shows


class TargetError(Exception):
    """The armature cannot be driven; the message says which joints or bones are missing."""


@dataclass
class Binding:
    bones: list          # per SMPL-X joint: the bone that is keyed for it, or None
    map_name: str        # "SMPL-X names", "mixamo", "rigify + 2 override(s)", "override"
    retargets: bool      # False: SMPL-X names, keyed by core/rig_pose.py directly


_maps: dict = {}


def builtin_maps(ft, joint_names) -> list:
    """assets/bone_maps/*.txt, read once per assets folder."""
    folder = os.path.join(ft.assets_dir(), "bone_maps")
    if folder not in _maps:
        _maps.clear()
        _maps[folder] = bone_map_files.load_folder(folder, joint_names) if os.path.isdir(folder) else []
    return _maps[folder]


def overrides(rig) -> list:
    """The rig's (joint, bone) pairs from the Bone Map editor, [] when it has none."""
    editor = getattr(rig, "freetalker_bone_map", None)
    return [(p.joint.strip(), p.bone) for p in editor.pairs if p.joint.strip()] if editor is not None else []


def detect(rig, joint_names, ft):
    """The best built-in map's Resolution on this rig's bones (None when no map finds a bone)."""
    return bone_map_files.choose(builtin_maps(ft, joint_names), joint_names, [b.name for b in rig.data.bones])


def bind(rig, joint_names, ft) -> Binding:
    """How this rig is driven; TargetError naming the missing SMPL-X joints (and the bones looked for)."""
    bone_names = [b.name for b in rig.data.bones]
    pairs = overrides(rig)
    direct = bone_map.map_joints_to_bones(joint_names, bone_names)
    if not pairs and not bone_map_files.missing(bone_map_files.Resolution(DIRECT, direct, 0, 0), joint_names,
                                                retarget_maths.REQUIRED_JOINTS):
        return Binding(direct, DIRECT, retargets=False)
    chosen = detect(rig, joint_names, ft)
    if pairs:
        try:
            chosen = bone_map_files.with_overrides(chosen, joint_names, bone_names, pairs)
        except ValueError as e:
            raise TargetError(f'the rig "{rig.name}": {e}') from None
    if chosen is None:
        shown = ", ".join(bone_names[:LISTED_BONES]) + (", …" if len(bone_names) > LISTED_BONES else "")
        raise TargetError(f'the rig "{rig.name}" has no bones that a bone map knows ({shown or "no bones"}): it needs '
                          "SMPL-X bone names, a built-in map's names (Mixamo, Rigify, Unreal, BVH rigs) or pairs "
                          "in its Bone Map")
    lacking = bone_map_files.missing(chosen, joint_names, retarget_maths.REQUIRED_JOINTS)
    if lacking:
        raise TargetError(f'the rig "{rig.name}" (bone map {chosen.map_name}) has no bones for the SMPL-X joints '
                          f"{_looked_for(lacking, chosen.map_name, ft, joint_names)}: add them in its Bone Map")
    return Binding(chosen.bones, chosen.map_name, retargets=True)


def _looked_for(joints, map_name, ft, joint_names) -> str:
    """'left_elbow (LeftForeArm), neck (Neck)': each missing joint with the names its map looks for."""
    maps = {m.name: m for m in builtin_maps(ft, joint_names)}
    found = maps.get(map_name.split(" + ")[0])
    names = bone_map_files.expected_names(found, joints) if found is not None else {}
    return ", ".join(f"{j} ({' or '.join(names[j])})" if names.get(j) else j for j in joints)


def target_rig(rig, binding: Binding) -> retarget_maths.TargetRig:
    """The armature as core/retarget.py sees it: bones parents-first, rest orientations and heads."""
    ordered = []
    pending = [b for b in rig.data.bones if b.parent is None]
    while pending:  # breadth-first from the roots, so every parent comes before its children
        bone = pending.pop(0)
        ordered.append(bone)
        pending.extend(bone.children)
    index = {b.name: i for i, b in enumerate(ordered)}
    return retarget_maths.TargetRig(
        bone_names=[b.name for b in ordered],
        bone_parents=[index[b.parent.name] if b.parent is not None else -1 for b in ordered],
        rest_rotations=np.array([tuple(b.matrix_local.to_quaternion()) for b in ordered]),
        rest_heads=np.array([tuple(b.head_local) for b in ordered]),
        object_matrix=np.array([list(row) for row in rig.matrix_world]),
        joint_bones=[index[name] if name is not None else -1 for name in binding.bones])


def mark(rig, binding: Binding, ft, obj, face: bool) -> dict:
    """The timeline's "arrive" keys (talk frame) that bring `rig`'s pelvis over `obj`, facing its −Y axis
    (the way Blender characters face) when `face`."""
    skeleton = ft.smplx_skeleton()
    front = obj.matrix_world.to_3x3() @ mathutils.Vector((0.0, -1.0, 0.0)) if face else None
    return retarget_maths.talk_frame_mark(list(skeleton.names), np.asarray(skeleton.rest), target_rig(rig, binding),
                                          tuple(obj.matrix_world.translation), None if front is None else tuple(front))


def channels(rig, binding: Binding, ft, rotations, translation, frames) -> list:
    """Keyframe channels (core.keyframe_arrays) of the generated motion retargeted onto `rig`'s mapped bones."""
    skeleton = ft.smplx_skeleton()
    names, parents = list(skeleton.names), [int(p) for p in skeleton.parents]
    described = target_rig(rig, binding)
    moved = retarget_maths.retarget(names, parents, np.asarray(skeleton.rest), rotations, translation, described)
    keyed = [b for b in described.joint_bones if b >= 0]
    pelvis = binding.bones[names.index(bone_map.PELVIS)]
    return keyframe_arrays.pose_channels(frames, [described.bone_names[b] for b in keyed], moved.rotations[:, keyed],
                                         pelvis, moved.pelvis_location)
