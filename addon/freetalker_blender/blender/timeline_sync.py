"""Shows the segments on Blender's timeline: a marker per segment start, a marker per generated
transition, and a sound strip per audio segment so playback and renders have the speech.

Everything the add-on puts there is named with the "FT " prefix; re-syncing replaces exactly those
and never touches the user's own markers or strips.
"""
from __future__ import annotations

import os

from ..core.segments import label
from . import compat

PREFIX = "FT "
TRANSITION = PREFIX + "transition"


def _ours(name: str) -> bool:
    return name.startswith(PREFIX)


def sync_segment_markers(scene, segments):
    for marker in [m for m in scene.timeline_markers if _ours(m.name) and m.name != TRANSITION]:
        scene.timeline_markers.remove(marker)
    for i, segment in enumerate(segments):
        scene.timeline_markers.new(PREFIX + label(segment, i), frame=segment.start_frame)


def mark_transitions(scene, transitions):
    """Replace the transition markers with those of the latest generation: [(frame, before, after)]."""
    for marker in [m for m in scene.timeline_markers if m.name == TRANSITION]:
        scene.timeline_markers.remove(marker)
    for frame, _before, _after in transitions:
        scene.timeline_markers.new(TRANSITION, frame=frame)


def _user_strip_plays(scene, path: str, start_frame: int) -> bool:
    for strip in compat.all_strips(scene):
        if _ours(strip.name) or strip.type != "SOUND" or strip.sound is None:
            continue
        if os.path.normpath(_abspath(strip.sound.filepath)) == os.path.normpath(path) \
                and strip.frame_final_start == start_frame:
            return True
    return False


def _abspath(path):
    import bpy
    return bpy.path.abspath(path)


def sync_sound_strips(scene, segments, warn=None):
    """One "FT" sound strip per audio segment, trimmed to the segment, playing from its audio offset.

    A Blender without audio support (no Audaspace) cannot hold sound strips: the strips are skipped
    and `warn(text)` says so once; the speech still conditioned the motion.
    """
    collection = compat.strips(scene)
    if collection is not None:
        for strip in [s for s in collection if _ours(s.name)]:
            collection.remove(strip)
    wanted = [(i, s) for i, s in enumerate(segments) if s.has_audio and os.path.isfile(s.audio)
              and not _user_strip_plays(scene, s.audio, s.start_frame)]
    if not wanted:
        return []
    if not compat.has_audio():
        if warn is not None:
            numbers = ", ".join(str(i + 1) for i, _ in wanted)
            which = "segment" if len(wanted) == 1 else "segments"
            warn(f"this Blender is built without audio (Audaspace): no sound strip for {which} {numbers}; "
                 "the speech still drove the motion")
        return []
    collection = compat.strips(scene, create=True)
    channel = 1 + max((s.channel for s in compat.all_strips(scene) if not _ours(s.name)), default=0)
    fps = compat.scene_fps(scene)
    made = []
    for i, segment in wanted:
        offset_frames = int(round(segment.audio_offset * fps))
        strip = collection.new_sound(PREFIX + label(segment, i), segment.audio, channel,
                                     segment.start_frame - offset_frames)
        strip.frame_offset_start = offset_frames
        strip.frame_final_end = min(segment.end_frame, strip.frame_final_end)
        made.append(strip)
    return made


def sync(scene, segments, warn=None):
    sync_segment_markers(scene, segments)
    sync_sound_strips(scene, segments, warn)


def snapshot(scene):
    """What sync() may change, to restore after a failed or cancelled generation."""
    markers = [(m.name, m.frame) for m in scene.timeline_markers]
    strip_names = {s.name for s in compat.all_strips(scene)}
    return markers, strip_names, scene.sequence_editor is not None


def restore(scene, saved):
    markers, strip_names, had_editor = saved
    remaining = list(markers)
    for marker in list(scene.timeline_markers):  # keep the user's markers as they are (camera bindings…)
        key = (marker.name, marker.frame)
        if key in remaining:
            remaining.remove(key)
        else:
            scene.timeline_markers.remove(marker)
    for name, frame in remaining:
        scene.timeline_markers.new(name, frame=frame)
    collection = compat.strips(scene)
    if collection is not None:
        for strip in [s for s in collection if s.name not in strip_names]:
            collection.remove(strip)
    if not had_editor and scene.sequence_editor is not None and not compat.all_strips(scene):
        scene.sequence_editor_clear()
