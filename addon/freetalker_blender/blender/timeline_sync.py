"""What a generation leaves on Blender's timeline besides its action: a marker per transition, named by
the segments it passes between ("FT transition 1→2"), and the snapshot that puts markers and strips
back after a failed or cancelled generation.

The segments themselves are Sequencer strips (sequencer_strips.py). Markers the add-on writes start
with "FT "; re-marking replaces exactly those and never touches the user's own markers.
"""
from __future__ import annotations

from . import compat

PREFIX = "FT "
TRANSITION = PREFIX + "transition"


def _ours(name: str) -> bool:
    return name.startswith(PREFIX)


def _segment_name(index: int) -> str:
    return "gap" if index < 0 else str(index + 1)


def transition_name(before: int, after: int) -> str:
    return f"{TRANSITION} {_segment_name(before)}→{_segment_name(after)}"


def remove_segment_markers(scene):
    """The per-segment markers of add-on versions before the Sequencer strips ("FT 1 (waves)")."""
    for marker in [m for m in scene.timeline_markers if _ours(m.name) and not m.name.startswith(TRANSITION)]:
        scene.timeline_markers.remove(marker)


def mark_transitions(scene, transitions):
    """Replace the transition markers with those of the latest generation: [(frame, before, after)]."""
    for marker in [m for m in scene.timeline_markers if m.name.startswith(TRANSITION)]:
        scene.timeline_markers.remove(marker)
    for frame, before, after in transitions:
        scene.timeline_markers.new(transition_name(before, after), frame=frame)


def snapshot(scene):
    """What a generation may change on the timeline, to restore after a failed or cancelled one."""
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
