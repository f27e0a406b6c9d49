"""Operators that edit the segment list: add (frame range, sound strip, by hand), remove, duplicate, move."""
import bpy
from bpy.props import EnumProperty

from . import compat, props, sequencer_strips

DEFAULT_SECONDS = 4.0  # a hand-added segment's length: above the 3.5 s a clip needs (docs/TIMELINE.md)


def _settings(context):
    return context.scene.freetalker


def _after_edit(context, warn=None):
    """The strips follow the list at once (the depsgraph handler would too, a moment later)."""
    sequencer_strips.sync(context.scene)
    if warn is not None:
        text = sequencer_strips.audio_warning(props.core_segments(_settings(context)))
        if text:
            warn(text)


def _new_segment(context, start, end):
    settings = _settings(context)
    segment = settings.segments.add()
    segment.start_frame, segment.end_frame = int(start), int(end)
    segment.gamma = settings.default_gamma
    settings.active_segment = len(settings.segments) - 1
    return segment


class FREETALKER_OT_segment_add_range(bpy.types.Operator):
    """Add a segment covering the scene's frame range (or the preview range when one is set)"""
    bl_idname = "freetalker.segment_add_range"
    bl_label = "Add Segment from Frame Range"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        scene = context.scene
        if scene.use_preview_range:
            start, end = scene.frame_preview_start, scene.frame_preview_end + 1
        else:
            start, end = scene.frame_start, scene.frame_end + 1  # Blender's end frame is inclusive
        _new_segment(context, start, end)
        _after_edit(context)
        return {"FINISHED"}


class FREETALKER_OT_segment_add_strip(bpy.types.Operator):
    """Add a speech segment from the active sound strip of the sequencer (its frames, file and offset)"""
    bl_idname = "freetalker.segment_add_strip"
    bl_label = "Add Segment from Sound Strip"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        strip = compat.active_strip(context.scene)
        return strip is not None and strip.type == "SOUND"

    def execute(self, context):
        strip = compat.active_strip(context.scene)
        if strip is None or strip.type != "SOUND" or strip.sound is None:
            self.report({"ERROR"}, "select a sound strip in the sequencer first")
            return {"CANCELLED"}
        segment = _new_segment(context, strip.frame_final_start, strip.frame_final_end)
        segment.audio = strip.sound.filepath
        # Trimmed-off frames at the strip's start are speech this segment does not hear.
        segment.audio_offset = max(0.0, strip.frame_offset_start / compat.scene_fps(context.scene))
        segment.gamma = 0.0 if not segment.text else segment.gamma
        _after_edit(context)
        return {"FINISHED"}


class FREETALKER_OT_segment_add(bpy.types.Operator):
    """Add a segment after the last one (4 s long), to fill in by hand"""
    bl_idname = "freetalker.segment_add"
    bl_label = "Add Segment"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        scene = context.scene
        settings = _settings(context)
        start = max([s.end_frame for s in settings.segments], default=scene.frame_start)
        length = max(1, int(round(DEFAULT_SECONDS * compat.scene_fps(scene))))
        _new_segment(context, start, start + length)
        _after_edit(context)
        return {"FINISHED"}


class _ActiveSegmentOperator:
    @classmethod
    def poll(cls, context):
        settings = context.scene.freetalker
        return 0 <= settings.active_segment < len(settings.segments)


class FREETALKER_OT_segment_remove(_ActiveSegmentOperator, bpy.types.Operator):
    """Delete the active segment"""
    bl_idname = "freetalker.segment_remove"
    bl_label = "Remove Segment"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        settings = _settings(context)
        settings.segments.remove(settings.active_segment)
        settings.active_segment = min(settings.active_segment, len(settings.segments) - 1)
        _after_edit(context)
        return {"FINISHED"}


class FREETALKER_OT_segment_duplicate(_ActiveSegmentOperator, bpy.types.Operator):
    """Copy the active segment and place the copy right after the last segment"""
    bl_idname = "freetalker.segment_duplicate"
    bl_label = "Duplicate Segment"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        settings = _settings(context)
        start = max(s.end_frame for s in settings.segments)
        copy = settings.segments.add()  # may move the collection in memory: look the source up afterwards
        props.copy_segment(copy, settings.segments[settings.active_segment])
        length = copy.end_frame - copy.start_frame
        copy.start_frame, copy.end_frame = start, start + length
        settings.active_segment = len(settings.segments) - 1
        _after_edit(context)
        return {"FINISHED"}


class FREETALKER_OT_segment_move(_ActiveSegmentOperator, bpy.types.Operator):
    """Move the active segment up or down the list (its frames stay as they are)"""
    bl_idname = "freetalker.segment_move"
    bl_label = "Move Segment"
    bl_options = {"REGISTER", "UNDO"}

    direction: EnumProperty(items=(("UP", "Up", ""), ("DOWN", "Down", "")))

    def execute(self, context):
        settings = _settings(context)
        index = settings.active_segment
        target = index - 1 if self.direction == "UP" else index + 1
        if not 0 <= target < len(settings.segments):
            return {"CANCELLED"}
        settings.segments.move(index, target)
        settings.active_segment = target
        _after_edit(context)
        return {"FINISHED"}


class FREETALKER_OT_timeline_sync(bpy.types.Operator):
    """Sync the segment list and its Sequencer strips now (strip edits → list, then list → strips)"""
    bl_idname = "freetalker.timeline_sync"
    bl_label = "Sync Strips"
    bl_options = {"REGISTER", "UNDO"}

    def execute(self, context):
        _after_edit(context, warn=lambda text: self.report({"WARNING"}, text))
        return {"FINISHED"}


classes = (FREETALKER_OT_segment_add_range, FREETALKER_OT_segment_add_strip, FREETALKER_OT_segment_add,
           FREETALKER_OT_segment_remove, FREETALKER_OT_segment_duplicate, FREETALKER_OT_segment_move,
           FREETALKER_OT_timeline_sync)

register, unregister = bpy.utils.register_classes_factory(classes)
