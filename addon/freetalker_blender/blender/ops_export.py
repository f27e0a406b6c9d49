"""File → Export helpers for the rig's current action: BVH, AMASS npz (native writers) and FBX (Blender's)."""
import bpy
from bpy.props import StringProperty
from bpy_extras.io_utils import ExportHelper

from . import exports, native, rig as rig_module


def _target_rig(context):
    try:
        names = list(native.load().smplx_skeleton().names)
    except native.NativeModuleMissing:
        return None
    return rig_module.find_rig(context.scene, names)


class _ExportRig(ExportHelper):
    @classmethod
    def poll(cls, context):
        rig = context.scene.freetalker.target or context.active_object
        return rig is not None and rig.type == "ARMATURE"

    def execute(self, context):
        rig = _target_rig(context)
        if rig is None:
            self.report({"ERROR"}, "no SMPL-X rig in the scene")
            return {"CANCELLED"}
        try:
            exports.export(rig, self.filepath)
        except (exports.ExportError, native.NativeModuleMissing) as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, f"wrote {self.filepath}")
        return {"FINISHED"}


class FREETALKER_OT_export_bvh(_ExportRig, bpy.types.Operator):
    """Export the rig's motion as an SMPL-X BVH (metres, Y up)"""
    bl_idname = "freetalker.export_bvh"
    bl_label = "Export SMPL-X BVH"
    filename_ext = ".bvh"
    filter_glob: StringProperty(default="*.bvh", options={"HIDDEN"})


class FREETALKER_OT_export_npz(_ExportRig, bpy.types.Operator):
    """Export the rig's motion as an AMASS/BEAT2-style SMPL-X npz"""
    bl_idname = "freetalker.export_npz"
    bl_label = "Export AMASS npz"
    filename_ext = ".npz"
    filter_glob: StringProperty(default="*.npz", options={"HIDDEN"})


class FREETALKER_OT_export_fbx(_ExportRig, bpy.types.Operator):
    """Export the rig, its proxy body and its motion as FBX (Blender's exporter, animation baked)"""
    bl_idname = "freetalker.export_fbx"
    bl_label = "Export FBX"
    filename_ext = ".fbx"
    filter_glob: StringProperty(default="*.fbx", options={"HIDDEN"})


class FREETALKER_OT_add_rig(bpy.types.Operator):
    """Add an SMPL-X armature (SMPL-X joint names under a root bone) with a proxy body, and make it the target"""
    bl_idname = "freetalker.add_rig"
    bl_label = "Add SMPL-X Rig"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        try:
            rig = rig_module.create_rig(context)
        except native.NativeModuleMissing as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        context.scene.freetalker.target = rig
        return {"FINISHED"}


def menu_export(self, context):
    self.layout.operator(FREETALKER_OT_export_bvh.bl_idname, text="FreeTalker SMPL-X BVH (.bvh)")
    self.layout.operator(FREETALKER_OT_export_npz.bl_idname, text="FreeTalker AMASS npz (.npz)")


def menu_add(self, context):
    self.layout.operator(FREETALKER_OT_add_rig.bl_idname, icon="OUTLINER_OB_ARMATURE")


classes = (FREETALKER_OT_export_bvh, FREETALKER_OT_export_npz, FREETALKER_OT_export_fbx, FREETALKER_OT_add_rig)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.TOPBAR_MT_file_export.append(menu_export)
    bpy.types.VIEW3D_MT_armature_add.append(menu_add)


def unregister():
    bpy.types.VIEW3D_MT_armature_add.remove(menu_add)
    bpy.types.TOPBAR_MT_file_export.remove(menu_export)
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
