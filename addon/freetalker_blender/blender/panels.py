"""The FreeTalker sidebar tab in the 3D viewport (N panel): Rig, Segments, Settings, Generate, Export.

Drawing only; every action is an operator, every value a scene property.
"""
from __future__ import annotations

import os

import bpy

from ..core import pose_keys, sampling_presets, segments as segment_rules
from . import compat, generate, native, ops_generate, ops_takes, sequencer_strips


class FREETALKER_UL_segments(bpy.types.UIList):
    def draw_item(self, context, layout, data, item, icon, active_data, active_propname, index=0):
        row = layout.row(align=True)
        has_audio, has_text = bool(item.audio), bool(item.text.strip())
        row.label(text=f"{index + 1}", icon="SPEAKER" if has_audio else ("TEXT" if has_text else "PAUSE"))
        row.label(text=f"{item.start_frame}–{item.end_frame}")
        what = item.text.strip() or (os.path.basename(item.audio) if has_audio else "idle")
        row.label(text=what)
        if has_audio and has_text:
            row.label(text=f"γ {item.gamma:.2f}")


class _Panel:
    bl_space_type = "VIEW_3D"
    bl_region_type = "UI"
    bl_category = "FreeTalker"


class FREETALKER_PT_main(_Panel, bpy.types.Panel):
    bl_label = "FreeTalker"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.freetalker
        row = layout.row(align=True)
        row.prop(settings, "target")
        row.operator("freetalker.add_rig", text="", icon="ADD")


class FREETALKER_PT_segments(_Panel, bpy.types.Panel):
    bl_label = "Segments"
    bl_parent_id = "FREETALKER_PT_main"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.freetalker
        row = layout.row()
        row.template_list("FREETALKER_UL_segments", "", settings, "segments", settings, "active_segment", rows=4)
        buttons = row.column(align=True)
        buttons.operator("freetalker.segment_add", text="", icon="ADD")
        buttons.operator("freetalker.segment_remove", text="", icon="REMOVE")
        buttons.operator("freetalker.segment_duplicate", text="", icon="DUPLICATE")
        buttons.separator()
        buttons.operator("freetalker.segment_move", text="", icon="TRIA_UP").direction = "UP"
        buttons.operator("freetalker.segment_move", text="", icon="TRIA_DOWN").direction = "DOWN"
        row = layout.row(align=True)
        row.operator("freetalker.segment_add_range", text="From Frame Range", icon="PREVIEW_RANGE")
        row.operator("freetalker.segment_add_strip", text="From Sound Strip", icon="SOUND")
        active = settings.segments[settings.active_segment] \
            if 0 <= settings.active_segment < len(settings.segments) else None
        if active is not None:
            _draw_segment(layout.box(), active)
        selected = sequencer_strips.active_strip_segment(context.scene)
        if selected is not None and selected != active:
            box = layout.box()
            box.label(text="Selected strip's segment", icon="SEQUENCE")
            _draw_gamma_and_seed(box, selected)
        layout.operator("freetalker.timeline_sync", icon="SEQUENCE")
        _draw_problems(layout, generate.problems(context.scene))


def _draw_segment(box, segment):
    row = box.row(align=True)
    row.prop(segment, "start_frame")
    row.prop(segment, "end_frame")
    box.prop(segment, "text")
    _draw_nearest_captions(box, segment.text)
    box.prop(segment, "audio")
    if segment.audio:
        box.prop(segment, "audio_offset")
    _draw_gamma_and_seed(box, segment)
    _draw_arrival(box, segment)


def _draw_arrival(box, segment):
    box.prop(segment, "use_arrive")
    if not segment.use_arrive:
        return
    col = box.column(align=True)
    col.prop(segment, "arrive_target")
    row = col.row(align=True)
    row.prop(segment, "use_arrive_facing", text="Face Its Front" if segment.arrive_target else "Face")
    if segment.arrive_target is None:
        sub = row.row()
        sub.enabled = segment.use_arrive_facing
        sub.prop(segment, "arrive_facing")
        row = col.row(align=True)
        row.prop(segment, "arrive_x")
        row.prop(segment, "arrive_z")
        col.prop(segment, "arrive_in")


def _draw_gamma_and_seed(box, segment):
    box.prop(segment, "gamma", slider=True)
    row = box.row(align=True)
    row.prop(segment, "use_seed")
    sub = row.row()
    sub.enabled = segment.use_seed
    sub.prop(segment, "seed")


class FREETALKER_PT_strip(bpy.types.Panel):
    """In the Sequencer's sidebar: the segment the active strip shows."""
    bl_space_type = "SEQUENCE_EDITOR"
    bl_region_type = "UI"
    bl_category = "FreeTalker"
    bl_label = "FreeTalker Segment"

    @classmethod
    def poll(cls, context):
        return sequencer_strips.active_strip_segment(context.scene) is not None

    def draw(self, context):
        segment = sequencer_strips.active_strip_segment(context.scene)
        _draw_segment(self.layout, segment)
        _draw_problems(self.layout, generate.problems(context.scene))


def _draw_nearest_captions(layout, prompt):
    """What the model will understand: the training captions nearest to the prompt."""
    try:
        near = generate.nearest_captions(prompt)
    except (ValueError, OSError, native.NativeModuleMissing) as e:  # OSError: a missing or unreadable model file
        layout.label(text=str(e).splitlines()[0], icon="ERROR")
        return
    if not near:
        return
    column = layout.column(align=True)
    column.label(text="The model reads it as:", icon="INFO")
    for caption, cosine in near:
        column.label(text=f"  {cosine:.2f}  {caption}")


def _draw_problems(layout, problems):
    if not problems:
        return
    box = layout.box()
    for problem in problems[:8]:
        box.label(text=str(problem), icon="ERROR" if problem.severity == "error" else "INFO")
    if len(problems) > 8:
        box.label(text=f"… and {len(problems) - 8} more")
    if segment_rules.errors(problems):
        box.label(text="Fix the errors above to generate.")


class FREETALKER_PT_settings(_Panel, bpy.types.Panel):
    bl_label = "Settings"
    bl_parent_id = "FREETALKER_PT_main"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        layout = self.layout
        layout.use_property_split = True
        settings = context.scene.freetalker
        layout.prop(settings, "steps_preset")
        if settings.steps_preset == "CUSTOM":
            layout.prop(settings, "custom_steps")
        layout.prop(settings, "method")
        layout.prop(settings, "gestures")
        layout.prop(settings, "plant_feet")
        layout.prop(settings, "default_gamma", slider=True)
        layout.prop(settings, "seed")
        layout.prop(settings, "threads")
        try:
            model = generate.resolved_model_path()
        except Exception as e:  # the panel still draws when the native module is missing
            layout.label(text=str(e), icon="ERROR")
            return
        layout.label(text=f"Model: {os.path.basename(model)} (add-on preferences)", icon="FILE")
        if settings.steps_preset == "DRAFT":
            draft = sampling_presets.choose("DRAFT", model, settings.method.lower(), settings.custom_steps,
                                            native.load().default_model_path())
            how = ("its own setting" if draft.distilled else "its card's draft setting" if draft.card_setting
                   else "the chosen sampler")
            eta = f", η {draft.eta:g}" if draft.eta else ""
            smoothed = f", smoothing {draft.smoothing:g}" if draft.smoothing else ""
            layout.label(text=f"Draft: {os.path.basename(draft.model)}, {draft.steps} {draft.method.upper()} steps"
                              f"{eta}{smoothed} ({how})", icon="INFO")


class FREETALKER_PT_generate(_Panel, bpy.types.Panel):
    bl_label = "Generate"
    bl_parent_id = "FREETALKER_PT_main"

    def draw(self, context):
        layout = self.layout
        settings = context.scene.freetalker
        if ops_generate.is_running():
            if hasattr(layout, "progress"):  # Blender 4.0+: a real progress bar
                layout.progress(factor=ops_generate.job_fraction(), type="BAR", text=ops_generate.job_status())
            else:
                layout.label(text=ops_generate.job_status(), icon="TIME")
            layout.operator("freetalker.cancel", icon="CANCEL")
            return
        layout.operator("freetalker.generate", icon="PLAY")
        if 0 <= settings.active_segment < len(settings.segments):
            layout.operator("freetalker.regenerate_segment", icon="FILE_REFRESH",
                            text=f"Regenerate Segment {settings.active_segment + 1}")
        _draw_pose_keys(layout, settings)
        if settings.last_report:
            layout.label(text=settings.last_report, icon="CHECKMARK")
        takes = ops_takes.rig_takes(settings.target)
        if takes:
            box = layout.box()
            box.label(text=f"Takes ({len(takes)})")
            active = compat.current_action(settings.target)
            for action, text in takes:
                box.operator("freetalker.use_take", text=text,
                             icon="RADIOBUT_ON" if action == active else "RADIOBUT_OFF").action = action.name


def _draw_pose_keys(layout, settings):
    box = layout.box()
    row = box.row(align=True)
    row.prop(settings, "keep_keys")
    row.operator("freetalker.key_pose", icon="KEYINGSET")
    box.operator("freetalker.keys_from_action", icon="ACTION")
    for key in sorted(settings.pose_keys, key=lambda k: k.frame):
        row = box.row(align=True)
        row.label(text=f"Frame {key.frame}: {pose_keys.describe(key.data)}", icon="DECORATE_KEYFRAME")
        row.operator("freetalker.pose_key_remove", text="", icon="X").frame = key.frame


class FREETALKER_PT_export(_Panel, bpy.types.Panel):
    bl_label = "Export"
    bl_parent_id = "FREETALKER_PT_main"
    bl_options = {"DEFAULT_CLOSED"}

    def draw(self, context):
        row = self.layout.row(align=True)
        row.operator("freetalker.export_bvh", text="BVH")
        row.operator("freetalker.export_npz", text="AMASS npz")
        row.operator("freetalker.export_fbx", text="FBX")


classes = (FREETALKER_UL_segments, FREETALKER_PT_main, FREETALKER_PT_segments, FREETALKER_PT_settings,
           FREETALKER_PT_generate, FREETALKER_PT_export, FREETALKER_PT_strip)

register, unregister = bpy.utils.register_classes_factory(classes)
