"""The Bone Map editor: SMPL-X joint → bone pairs on the target armature, laid over the detected map.

The pairs live on the armature object (`object.freetalker_bone_map`), so they are saved in the .blend
and travel with the character. A pair with an empty bone leaves that joint unmapped. The panel says
which map drives the rig now, or what is missing.
"""
from __future__ import annotations

import bpy
from bpy.props import CollectionProperty, IntProperty, PointerProperty, StringProperty

from . import native, retarget


class FREETALKER_PG_bone_pair(bpy.types.PropertyGroup):
    joint: StringProperty(name="SMPL-X joint", description="SMPL-X joint name, e.g. left_elbow")
    bone: StringProperty(name="Bone", description="The armature's bone that stands for it (empty: leave unmapped)")


class FREETALKER_PG_bone_map(bpy.types.PropertyGroup):
    pairs: CollectionProperty(type=FREETALKER_PG_bone_pair)
    active_pair: IntProperty(name="Active pair", default=0)


class FREETALKER_UL_bone_pairs(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index=0):
        row = layout.row(align=True)
        row.prop(item, "joint", text="", emboss=False)
        row.prop_search(item, "bone", data.id_data.data, "bones", text="")


def _target(context):
    rig = context.scene.freetalker.target
    return rig if rig is not None and rig.type == "ARMATURE" else None


class _NeedsTarget:
    @classmethod
    def poll(cls, context):
        return _target(context) is not None


class FREETALKER_OT_bone_pair_add(_NeedsTarget, bpy.types.Operator):
    """Add an SMPL-X joint → bone pair to the Rig's bone map"""
    bl_idname = "freetalker.bone_pair_add"
    bl_label = "Add Pair"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        editor = _target(context).freetalker_bone_map
        editor.pairs.add()
        editor.active_pair = len(editor.pairs) - 1
        return {"FINISHED"}


class FREETALKER_OT_bone_pair_remove(_NeedsTarget, bpy.types.Operator):
    """Remove the selected pair from the Rig's bone map"""
    bl_idname = "freetalker.bone_pair_remove"
    bl_label = "Remove Pair"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        editor = _target(context).freetalker_bone_map
        if 0 <= editor.active_pair < len(editor.pairs):
            editor.pairs.remove(editor.active_pair)
            editor.active_pair = min(editor.active_pair, len(editor.pairs) - 1)
        return {"FINISHED"}


class FREETALKER_OT_bone_map_fill(_NeedsTarget, bpy.types.Operator):
    """Replace the pairs with the bone map detected for the Rig, to edit it"""
    bl_idname = "freetalker.bone_map_fill"
    bl_label = "From Detected Map"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        rig = _target(context)
        try:
            ft = native.load()
        except native.NativeModuleMissing as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        names = list(ft.smplx_skeleton().names)
        detected = retarget.detect(rig, names, ft)
        if detected is None:
            self.report({"WARNING"}, f'no built-in bone map knows the bones of "{rig.name}"')
            return {"CANCELLED"}
        editor = rig.freetalker_bone_map
        editor.pairs.clear()
        for joint, bone in zip(names, detected.bones):
            if bone is not None:
                pair = editor.pairs.add()
                pair.joint, pair.bone = joint, bone
        self.report({"INFO"}, f"{len(editor.pairs)} pairs from the {detected.map_name} bone map")
        return {"FINISHED"}


class FREETALKER_OT_bone_map_clear(_NeedsTarget, bpy.types.Operator):
    """Remove every pair: the Rig goes back to the detected bone map"""
    bl_idname = "freetalker.bone_map_clear"
    bl_label = "Clear Pairs"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        _target(context).freetalker_bone_map.pairs.clear()
        return {"FINISHED"}


def binding_status(rig) -> tuple:
    """(icon, text): how the rig is driven now, or why it cannot be."""
    try:
        ft = native.load()
        binding = retarget.bind(rig, list(ft.smplx_skeleton().names), ft)
    except (retarget.TargetError, native.NativeModuleMissing, ValueError, OSError) as e:
        return "ERROR", str(e)
    mapped = sum(b is not None for b in binding.bones)
    how = "keyed directly" if not binding.retargets else "retargeted"
    return "CHECKMARK", f"{binding.map_name}: {mapped} of {len(binding.bones)} joints, {how}"


class FREETALKER_PT_bone_map(bpy.types.Panel):
    bl_label = "Bone Map"
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "FreeTalker"
    bl_parent_id = "FREETALKER_PT_main"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        rig = _target(context)
        if rig is None:
            layout.label(text="Choose an armature as the Rig", icon="INFO")
            return
        icon, text = binding_status(rig)
        layout.label(text=text, icon=icon)
        editor = rig.freetalker_bone_map
        row = layout.row()
        row.template_list("FREETALKER_UL_bone_pairs", "", editor, "pairs", editor, "active_pair", rows=4)
        buttons = row.column(align=True)
        buttons.operator("freetalker.bone_pair_add", text="", icon="ADD")
        buttons.operator("freetalker.bone_pair_remove", text="", icon="REMOVE")
        row = layout.row(align=True)
        row.operator("freetalker.bone_map_fill", icon="IMPORT")
        row.operator("freetalker.bone_map_clear", icon="X")


classes = (FREETALKER_PG_bone_pair, FREETALKER_PG_bone_map, FREETALKER_UL_bone_pairs, FREETALKER_OT_bone_pair_add,
           FREETALKER_OT_bone_pair_remove, FREETALKER_OT_bone_map_fill, FREETALKER_OT_bone_map_clear,
           FREETALKER_PT_bone_map)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Object.freetalker_bone_map = PointerProperty(type=FREETALKER_PG_bone_map, options={"HIDDEN"})


def unregister():
    del bpy.types.Object.freetalker_bone_map
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
