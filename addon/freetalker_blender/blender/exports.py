"""Export a rig's current action: BVH and AMASS-style npz through the native writers, FBX through Blender's."""
from __future__ import annotations

import os

import bpy
import numpy as np

from ..core import bone_map, keyframe_arrays, rig_pose
from ..core.output_set import OutputError, OutputSet
from . import compat, keyframes, native, rig as rig_module


class ExportError(Exception):
    pass


def motion_clip(rig):
    """The rig's current action as a freetalker MotionClip (FreeTalker axes, metres, scene fps)."""
    ft = native.load()
    action = compat.current_action(rig)
    if action is None:
        raise ExportError(f'"{rig.name}" has no action to export: generate a motion first')
    joint_names = list(ft.smplx_skeleton().names)
    mapping = bone_map.map_joints_to_bones(joint_names, [b.name for b in rig.data.bones])
    if mapping[0] is None:
        raise ExportError(f'"{rig.name}" has no "{bone_map.PELVIS}" bone')
    first, last = keyframes.action_frame_range(action)
    frames = keyframe_arrays.key_frames(first, last - first + 1)
    pose, locations = keyframes.read_channels(action, compat.current_slot(rig), mapping, frames)
    rest = rig_module.bone_rest_quaternions(rig, mapping)
    rotations = rig_pose.local_rotations(pose, rest)
    scale = rig_module.rig_scale(rig, mapping, rig_module.skeleton_layout(ft)[2])
    translation = rig_pose.translation_from_locations(locations, rest[0], scale)
    return ft.MotionClip(np.ascontiguousarray(rotations), np.ascontiguousarray(translation),
                         compat.scene_fps(bpy.context.scene))


def _check_folder(path):
    folder = os.path.dirname(os.path.abspath(path))
    if not os.path.isdir(folder):
        raise ExportError(f'cannot write "{path}": folder "{folder}" does not exist')


def export_bvh(rig, path: str):
    _check_folder(path)
    ft = native.load()
    try:
        ft.write_smplx_bvh(path, ft.smplx_skeleton(), motion_clip(rig))
    except (ValueError, OSError) as e:  # OSError: PermissionError for a folder that may not be written
        raise ExportError(str(e)) from None


def export_npz(rig, path: str):
    """AMASS/BEAT2 layout (poses T×165, trans, betas, mocap_frame_rate, gender), Y up as FreeTalker writes it."""
    _check_folder(path)
    ft = native.load()
    motion = ft.SmplxMotion()
    motion.clip = motion_clip(rig)
    motion.gender = "neutral"
    motion.betas = [0.0] * 10  # the SMPL-X add-ons refuse files without betas (anchors.md B6); zero = neutral shape
    try:
        ft.write_smplx_npz(path, motion)
    except (ValueError, OSError) as e:  # OSError: PermissionError for a folder that may not be written
        raise ExportError(str(e)) from None


def export_fbx(rig, path: str):
    """FBX of the rig (and its children) with the animation baked, through Blender's own exporter."""
    _check_folder(path)
    if not hasattr(bpy.ops.export_scene, "fbx"):
        raise ExportError("Blender's FBX exporter (io_scene_fbx) is not enabled")
    selected = [o for o in bpy.context.view_layer.objects if o.select_get()]
    active = bpy.context.view_layer.objects.active
    try:
        for obj in selected:
            obj.select_set(False)
        rig.select_set(True)
        for child in rig.children:
            child.select_set(True)
        bpy.context.view_layer.objects.active = rig
        result = bpy.ops.export_scene.fbx(filepath=path, use_selection=True, object_types={"ARMATURE", "MESH"},
                                          add_leaf_bones=False, bake_anim=True, bake_anim_use_all_actions=False,
                                          bake_anim_simplify_factor=0.0)
    finally:
        for obj in bpy.context.view_layer.objects:
            obj.select_set(obj in selected)
        bpy.context.view_layer.objects.active = active
    if result != {"FINISHED"}:
        raise ExportError(f"the FBX exporter returned {result}")


EXPORTERS = {".bvh": export_bvh, ".npz": export_npz, ".fbx": export_fbx}


def write(rig, path: str):
    """Writes the export `path` names by its extension, as it is (the CLI's output set gives temporaries)."""
    extension = os.path.splitext(path)[1].lower()
    if extension not in EXPORTERS:
        raise ExportError(f'"{path}": unknown export format (use {", ".join(EXPORTERS)})')
    EXPORTERS[extension](rig, path)


def export(rig, path: str):
    """An export from the UI, under the CLI's output policy (core/output_set.py): never over the open
    .blend, the right extension, a writable folder; written to a temporary and renamed into place, so a
    failing exporter (FBX is Blender's, and writes as it goes) leaves no partial file."""
    extension = os.path.splitext(path)[1].lower()
    if extension not in EXPORTERS:
        raise ExportError(f'"{path}": unknown export format (use {", ".join(EXPORTERS)})')
    outputs = OutputSet([bpy.data.filepath])
    try:
        outputs.add(path, (extension,), "export")
        with outputs.writing() as temporary:
            EXPORTERS[extension](rig, temporary(path))
    except OutputError as e:
        raise ExportError(str(e)) from None
