"""What a generation leaves on Blender's timeline besides its action: each transition as a marked
region — a muted orange colour strip on the Sequencer's channel 32 covering the frames DoubleTake
blended there, and a marker on its first frame — named by the segments it passes between
("FT transition 1→2"), and the snapshot that puts markers and strips back after a failed or
cancelled generation.

The segments themselves are Sequencer strips (sequencer_strips.py). Markers the add-on writes start
with "FT "; transition strips carry the TRANSITION_KEY property. Re-marking replaces exactly those and
never touches the user's own markers or strips.
"""
from __future__ import annotations

from . import compat

PREFIX = "FT "
TRANSITION = PREFIX + "transition"
TRANSITION_KEY = "freetalker_transition"  # on a transition strip: [before, after] segment indices
TRANSITION_CHANNEL = 32                   # above the segments' channels 30 and 31
TRANSITION_COLOR = (0.85, 0.45, 0.1)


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


def is_transition_strip(strip) -> bool:
    return strip.get(TRANSITION_KEY) is not None


def transition_strips(scene) -> list:
    return [s for s in compat.all_strips(scene) if is_transition_strip(s)]


def mark_transitions(scene, regions):
    """Replace the transition regions with those of the latest generation:
    [(first frame, end frame (exclusive), before, after)], as core.timeline.transition_regions gives."""
    for marker in [m for m in scene.timeline_markers if m.name.startswith(TRANSITION)]:
        scene.timeline_markers.remove(marker)
    collection = compat.strips(scene, create=bool(regions))
    for strip in transition_strips(scene):
        collection.remove(strip)
    for first, end, before, after in regions:
        name = transition_name(before, after)
        scene.timeline_markers.new(name, frame=first)
        strip = compat.new_effect_strip(collection, name, "COLOR", TRANSITION_CHANNEL, first, end)
        strip[TRANSITION_KEY] = [before, after]
        strip.color = TRANSITION_COLOR
        strip.mute = True  # they annotate the timeline; renders show the camera, never them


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
