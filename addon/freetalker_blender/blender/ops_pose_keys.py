"""Keep My Keys (issue 19 §3): Keep This Pose stores the SMPL-X rig's current pose (the selected bones,
or all of them) at the current frame as a pose key, and From My Keyframes stores one per frame the
animator keyed in the rig's own action; Generate with Keep My Keys on inpaints the motion
around the stored keys, so each is hit at its frame with no pop (engine/pose_keys.h). The keys live in
the scene (saved in the .blend, undoable), apart from the takes, so a new take never overwrites them."""
from __future__ import annotations

import json
from dataclasses import dataclass

import bpy

from ..core import pose_keys
from . import compat, native, rig as rig_module, retarget


def _keyed_joints(rig, mapping, context) -> list:
    """Joint indices of the selected pose bones (in Pose Mode), else every mapped bone."""
    selected = set()
    if context.mode == "POSE":
        selected = {b.name for b in rig.pose.bones if compat.bone_selected(b)}
    keyed = [j for j, name in enumerate(mapping) if name is not None and (not selected or name in selected)]
    return keyed


@dataclass
class RigReading:
    """What reading poses off the SMPL-X rig needs, worked out once per operator run."""
    joint_names: list
    mapping: list      # SMPL-X joint → bone name (None where the rig has none)
    rest: object       # (J, 4) bone rest orientations
    scale: float       # rig units per metre


def rig_reading(rig) -> RigReading:
    """ValueError (or retarget.TargetError) when `rig` cannot be read as SMPL-X."""
    ft = native.load()
    joint_names = list(ft.smplx_skeleton().names)
    binding = retarget.bind(rig, joint_names, ft)
    if binding.retargets:
        raise ValueError(f'Keep This Pose works on the SMPL-X rig; "{rig.name}" is retargeted through the '
                         f"{binding.map_name} bone map")
    mapping = binding.bones
    return RigReading(joint_names, mapping, rig_module.bone_rest_quaternions(rig, mapping),
                      rig_module.rig_scale(rig, mapping, rig_module.skeleton_layout(ft)[2]))


def capture(context, rig, reading: RigReading, bones=None) -> str:
    """The rig's current pose as a stored key's JSON (of `bones` when given, else the selection or all);
    ValueError with a readable message when it cannot be."""
    mapping = reading.mapping
    keyed = _keyed_joints(rig, mapping, context) if bones is None else \
        [j for j, name in enumerate(mapping) if name is not None and name in bones]
    if not keyed:
        raise ValueError(f'"{rig.name}" has none of the SMPL-X bones ' + ("selected" if bones is None else "keyed there"))
    for j in keyed:
        bone = rig.pose.bones[mapping[j]]
        if bone.rotation_mode != "QUATERNION":
            raise ValueError(f'bone "{bone.name}" uses {bone.rotation_mode} rotation; Keep This Pose reads quaternions '
                             "(the rig's generated takes use them)")
    pose = [tuple(rig.pose.bones[name].rotation_quaternion) if name is not None else (1.0, 0.0, 0.0, 0.0)
            for name in mapping]
    pelvis = rig.pose.bones[mapping[pose_keys.PELVIS]]
    return json.dumps(pose_keys.pose_key(reading.joint_names, keyed, pose, reading.rest, tuple(pelvis.location),
                                         reading.scale))


def _target_rig(context):
    rig = context.scene.freetalker.target
    return rig if rig is not None and rig.type == "ARMATURE" else None


def _store(settings, frame: int, data: str):
    """One kept pose per frame: a new one replaces the frame's earlier one; Keep My Keys goes on."""
    existing = [k for k in settings.pose_keys if k.frame == frame]
    key = existing[0] if existing else settings.pose_keys.add()
    key.frame, key.data = frame, data
    settings.keep_keys = True


class FREETALKER_OT_key_pose(bpy.types.Operator):
    """Keep the rig's pose at this frame (the selected bones in Pose Mode, else all): Generate with Keep My
    Keys makes the motion hit it"""
    bl_idname = "freetalker.key_pose"
    bl_label = "Keep This Pose"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        return _target_rig(context) is not None

    def execute(self, context):
        scene, rig = context.scene, _target_rig(context)
        try:
            data = capture(context, rig, rig_reading(rig))
        except (ValueError, RuntimeError, retarget.TargetError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        _store(scene.freetalker, scene.frame_current, data)
        self.report({"INFO"}, f"pose kept at frame {scene.frame_current}: {pose_keys.describe(data)}")
        return {"FINISHED"}


def _blocking_action(rig):
    """The rig's active action when it is the animator's own (not a FreeTalker take), else None."""
    action = compat.current_action(rig)
    return action if action is not None and action.get("freetalker") is None else None


class FREETALKER_OT_keys_from_action(bpy.types.Operator):
    """Keep the poses of the rig's own keyframes (its active action, when it is not a FreeTalker take):
    one pose key per keyed frame, holding the bones keyed there"""
    bl_idname = "freetalker.keys_from_action"
    bl_label = "From My Keyframes"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        rig = _target_rig(context)
        return rig is not None and _blocking_action(rig) is not None

    def execute(self, context):
        scene, rig = context.scene, _target_rig(context)
        action = _blocking_action(rig)
        curves = [(c.data_path, [p.co[0] for p in c.keyframe_points])
                  for c in compat.action_fcurves(action, compat.current_slot(rig))]
        by_frame = pose_keys.keyed_bones_by_frame(curves)
        if not by_frame:
            self.report({"ERROR"}, f'"{action.name}" keys no bone of "{rig.name}"')
            return {"CANCELLED"}
        current, kept = scene.frame_current, []
        try:
            reading = rig_reading(rig)
            for frame, bones in by_frame.items():
                scene.frame_set(frame)  # the action evaluated there: the keyed pose
                kept.append((frame, capture(context, rig, reading, bones)))
        except (ValueError, RuntimeError, retarget.TargetError) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        finally:
            scene.frame_set(current)
        for frame, data in kept:
            _store(scene.freetalker, frame, data)
        self.report({"INFO"}, f'kept {len(kept)} pose(s) from "{action.name}" (frames {", ".join(str(f) for f, _ in kept)})')
        return {"FINISHED"}


class FREETALKER_OT_pose_key_remove(bpy.types.Operator):
    """Forget this pose key"""
    bl_idname = "freetalker.pose_key_remove"
    bl_label = "Remove Pose Key"
    bl_options = {"REGISTER", "UNDO"}

    frame: bpy.props.IntProperty(name="Frame")

    def execute(self, context):
        keys = context.scene.freetalker.pose_keys
        for i, key in enumerate(keys):
            if key.frame == self.frame:
                keys.remove(i)
                return {"FINISHED"}
        return {"CANCELLED"}


classes = (FREETALKER_OT_key_pose, FREETALKER_OT_keys_from_action, FREETALKER_OT_pose_key_remove)
register, unregister = bpy.utils.register_classes_factory(classes)
