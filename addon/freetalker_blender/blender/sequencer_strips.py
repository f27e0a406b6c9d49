"""The segments as strips in the Video Sequencer, both ways (docs/ADDON.md, "Sequencer strips").

Each segment is shown on the add-on's own channels: its text part on channel 30 (a text strip holding
the prompt; a grey colour strip for an idle segment) and its audio part on channel 31 (the sound strip,
so the speech plays; a blue colour placeholder where this Blender has no audio, the file is missing,
or a strip of the user's already plays that speech there). A strip is the add-on's when it carries the
segment id property, whatever channel Blender shuffled it to; nothing else is ever touched.

`sync(scene)` first reads the user's edits of those strips back into the segment list
(core/strip_sync.py), then writes the list onto the strips, in place, so a strip being dragged is never
replaced. It runs after every list edit, on Generate, on file load, and from a depsgraph handler
whenever the strips or the list changed since the last sync.
"""
from __future__ import annotations

import contextlib
import os
import uuid

import bpy
from bpy.app.handlers import persistent

from ..core import strip_sync
from ..core.segments import label
from . import compat, props, timeline_sync

CHANNELS = {strip_sync.TEXT_PART: 30, strip_sync.AUDIO_PART: 31}
UID_KEY = "freetalker_segment"      # the segment's id, on the segment item (uid) and on its strips
PART_KEY = "freetalker_part"
WRITTEN_KEY = "freetalker_written"  # [first frame, end frame, trimmed speech frames or -1] as last written
WRITTEN_TEXT_KEY = "freetalker_written_text"
PREFIX = "FT "
IDLE_COLOR = (0.35, 0.35, 0.35)
AUDIO_PLACEHOLDER_COLOR = (0.2, 0.35, 0.6)

_state = {"busy": False, "last": {}}  # re-entrancy guard; signature of each scene after its last sync


def ours(strip) -> bool:
    return strip.get(UID_KEY) is not None


def our_strips(scene) -> list:
    return [s for s in compat.all_strips(scene) if ours(s)]


def active_strip_segment(scene):
    """The segment item the Sequencer's active strip shows, or None."""
    strip = compat.active_strip(scene)
    if strip is None or not ours(strip):
        return None
    return next((item for item in scene.freetalker.segments if item.uid == str(strip[UID_KEY])), None)


def new_uid() -> str:
    return uuid.uuid4().hex[:12]


@contextlib.contextmanager
def paused():
    """No syncing from the handler meanwhile (our own writes, or a test that wants a stale file)."""
    was, _state["busy"] = _state["busy"], True
    try:
        yield
    finally:
        _state["busy"] = was


def sync(scene, warn=None) -> None:
    """Strips → segment list (the user's Sequencer edits), then segment list → strips."""
    with paused():
        strips = our_strips(scene)
        states = [_read(i, s) for i, s in enumerate(strips)]
        settings = scene.freetalker
        listed = [(item.uid, props.segment_to_core(item)) for item in settings.segments]
        result = strip_sync.reconcile(listed, states, compat.scene_fps(scene), new_uid)
        _apply_to_list(settings, result)
        for key, uid in result.retag.items():
            strips[key][UID_KEY] = uid
        write(scene)
        timeline_sync.remove_segment_markers(scene)
    _state["last"][scene.as_pointer()] = _signature(scene)


def _read(key, strip) -> strip_sync.StripState:
    written = list(strip.get(WRITTEN_KEY, ()))
    start, end = int(strip.frame_final_start), int(strip.frame_final_end)
    if len(written) != 3:  # no record (edited by hand?): take the strip as it is
        written = [start, end, -1]
    sound = strip.type == "SOUND"
    return strip_sync.StripState(
        key, str(strip[UID_KEY]), str(strip.get(PART_KEY, strip_sync.TEXT_PART)), start, end,
        int(written[0]), int(written[1]), text=strip.text if strip.type == "TEXT" else "",
        written_text=strip.get(WRITTEN_TEXT_KEY) if strip.type == "TEXT" else "",  # colour strips hold no prompt
        offset=int(round(strip.frame_offset_start)) if sound else None,
        written_offset=int(written[2]) if sound and written[2] >= 0 else None)


def _apply_to_list(settings, result):
    """Makes the list match `result`: ids given, deleted segments removed, copies added, fields, order."""
    items = settings.segments
    active = settings.active_segment
    active_uid = items[active].uid if 0 <= active < len(items) else ""
    listed = {item.uid for item in items if item.uid}
    named = iter([uid for uid, _ in result.segments if uid not in listed and uid not in result.source])
    for item in items:
        if not item.uid:
            item.uid = next(named)
    wanted = {uid for uid, _ in result.segments}
    for index in reversed(range(len(items))):
        if items[index].uid not in wanted:
            items.remove(index)
    for copy_uid, source_uid in result.source.items():
        copy = items.add()  # may move the collection in memory: look the source up afterwards
        props.copy_segment(copy, items[_index(items, source_uid)])
        copy.uid = copy_uid
    for position, (uid, segment) in enumerate(result.segments):
        _update_item(items[_index(items, uid)], segment)
        current = _index(items, uid)
        if current != position:
            items.move(current, position)
    if active_uid in wanted:
        settings.active_segment = _index(items, active_uid)
    elif active >= len(items):
        settings.active_segment = len(items) - 1


def _index(items, uid) -> int:
    return next(i for i, item in enumerate(items) if item.uid == uid)


def _update_item(item, segment):
    """Writes only what changed, so an unchanged list stays untouched (no update, no undo noise)."""
    changes = {"start_frame": segment.start_frame, "end_frame": segment.end_frame, "text": segment.text}
    if not segment.has_audio:
        changes["audio"] = ""
    if abs(item.audio_offset - segment.audio_offset) > 1e-6:
        changes["audio_offset"] = segment.audio_offset
    for key, value in changes.items():
        if getattr(item, key) != value:
            setattr(item, key, value)


def write(scene) -> None:
    """Segment list → strips: one per part, updated in place; stale strips of the add-on removed."""
    items = list(scene.freetalker.segments)
    stale = [s for s in compat.all_strips(scene) if _legacy(s)]
    wanted = {}
    for index, item in enumerate(items):
        segment = props.segment_to_core(item)
        for part, kind in _parts(scene, segment):
            wanted[(item.uid, part)] = (index, segment, kind)
    found = {}
    for strip in our_strips(scene):
        key = (str(strip[UID_KEY]), str(strip.get(PART_KEY, strip_sync.TEXT_PART)))
        if key in wanted and key not in found and _fits(strip, wanted[key]):
            found[key] = strip
        else:
            stale.append(strip)
    collection = compat.strips(scene)
    for strip in stale:
        collection.remove(strip)
    for (uid, part), (index, segment, kind) in wanted.items():
        strip = found.get((uid, part)) or _new_strip(scene, uid, part, kind, segment)
        _place(strip, segment, compat.scene_fps(scene))
        _describe(strip, part, kind, segment, index)
        written = [int(strip.frame_final_start), int(strip.frame_final_end),
                   int(round(strip.frame_offset_start)) if kind == "SOUND" else -1]
        if list(strip.get(WRITTEN_KEY, ())) != written:
            strip[WRITTEN_KEY] = written
    _keep_renders_on_the_camera(scene)


def _legacy(strip) -> bool:
    """The sound strips of add-on versions before the Sequencer sync (named "FT …", no id)."""
    return not ours(strip) and strip.type == "SOUND" and strip.name.startswith(PREFIX)


def _parts(scene, segment):
    """[(part, strip type)] showing `segment`."""
    parts = []
    if strip_sync.text_part_needed(segment):
        parts.append((strip_sync.TEXT_PART, "TEXT" if segment.has_text else "COLOR"))
    if segment.has_audio:
        playable = compat.has_audio() and os.path.isfile(segment.audio) \
            and not _user_strip_plays(scene, segment.audio, segment.start_frame)
        parts.append((strip_sync.AUDIO_PART, "SOUND" if playable else "COLOR"))
    return parts


def _fits(strip, wanted) -> bool:
    _position, segment, kind = wanted
    if strip.type != kind:
        return False
    return kind != "SOUND" or strip.sound is not None and _same_file(strip.sound.filepath, segment.audio)


def _same_file(a, b) -> bool:
    return os.path.normpath(bpy.path.abspath(a)) == os.path.normpath(b)


def _user_strip_plays(scene, path: str, start_frame: int) -> bool:
    """A strip of the user's already plays this speech at the segment's start (the one it was made from)."""
    return any(not ours(s) and s.type == "SOUND" and s.sound is not None and _same_file(s.sound.filepath, path)
               and s.frame_final_start == start_frame for s in compat.all_strips(scene))


def _new_strip(scene, uid, part, kind, segment):
    collection = compat.strips(scene, create=True)
    channel, start = CHANNELS[part], segment.start_frame
    if kind == "SOUND":
        strip = collection.new_sound(PREFIX + uid, segment.audio, channel, start)
    else:
        strip = compat.new_effect_strip(collection, PREFIX + uid, kind, channel, start, max(segment.end_frame, start + 1))
    strip[UID_KEY], strip[PART_KEY] = uid, part
    return strip


def _place(strip, segment, fps):
    """Puts the strip on the segment's frames, changing nothing that is already right."""
    start, end = segment.start_frame, max(segment.end_frame, segment.start_frame + 1)
    if strip.type == "SOUND":
        trimmed = int(round(segment.audio_offset * fps))  # the speech before the segment is cut off
        if int(round(strip.frame_offset_start)) != trimmed:
            strip.frame_offset_start = trimmed
        if int(strip.frame_final_start) != start:
            strip.frame_start += start - strip.frame_final_start
        end = min(end, int(strip.frame_start + strip.frame_duration))  # not past the end of the speech
    elif int(strip.frame_final_start) != start:
        strip.frame_start += start - strip.frame_final_start
    if int(strip.frame_final_end) != end:
        strip.frame_final_end = end


def _describe(strip, part, kind, segment, index):
    """Name (number and prompt, as the list shows them), text, colour; picture strips muted."""
    name = PREFIX + (label(segment, index) if part == strip_sync.TEXT_PART
                     else f"{index + 1} ({os.path.basename(segment.audio)})")
    if strip.name != name:
        strip.name = name
    if kind == "TEXT" and strip.text != segment.text:
        strip.text = segment.text
    if kind == "TEXT" and strip.get(WRITTEN_TEXT_KEY) != segment.text:
        strip[WRITTEN_TEXT_KEY] = segment.text
    if kind == "COLOR":
        color = IDLE_COLOR if part == strip_sync.TEXT_PART else AUDIO_PLACEHOLDER_COLOR
        if tuple(strip.color) != color:
            strip.color = color
    if kind != "SOUND" and not strip.mute:
        strip.mute = True  # they annotate the timeline; renders show the camera, never them


def _keep_renders_on_the_camera(scene):
    """Picture strips make Blender render the Sequencer instead of the camera (black, as ours are muted).

    While the add-on's strips are the only picture strips, Sequencer rendering is switched off; with
    picture strips of the user's, the setting is theirs.
    """
    pictures = [s for s in compat.all_strips(scene) if s.type != "SOUND"]
    if pictures and all(ours(s) or timeline_sync.is_transition_strip(s) for s in pictures) \
            and scene.render.use_sequencer:
        scene.render.use_sequencer = False


def audio_warning(segments):
    """The warning for audio segments a Blender without Audaspace cannot give a sound strip, or None."""
    numbers = [str(i + 1) for i, s in enumerate(segments) if s.has_audio and os.path.isfile(s.audio)]
    if not numbers or compat.has_audio():
        return None
    which = "segment" if len(numbers) == 1 else "segments"
    return (f"this Blender is built without audio (Audaspace): no sound strip for {which} {', '.join(numbers)}; "
            "the speech still drove the motion")


def _signature(scene):
    strips = tuple((s.name, str(s[UID_KEY]), s.channel, s.frame_final_start, s.frame_final_end, s.frame_offset_start,
                    s.text if s.type == "TEXT" else "") for s in our_strips(scene))
    items = tuple((i.uid, i.start_frame, i.end_frame, i.text, i.audio, round(i.audio_offset, 6))
                  for i in scene.freetalker.segments)
    return strips, items


def _needs_sync(scene) -> bool:
    return bool(len(scene.freetalker.segments) or our_strips(scene)
                or any(_legacy(s) for s in compat.all_strips(scene)))


@persistent
def _on_depsgraph_update(scene, _depsgraph=None):
    """The cheap check: sync only when the add-on's strips or the list changed since the last sync."""
    if _state["busy"] or scene is None or getattr(scene, "freetalker", None) is None:
        return
    if _state["last"].get(scene.as_pointer()) == _signature(scene) or not _needs_sync(scene):
        return
    try:
        sync(scene)
    except Exception as e:  # a handler must never raise into Blender's update loop
        print(f"FreeTalker: could not sync the Sequencer strips: {e}")


@persistent
def _on_load(_filepath=None):
    _state["last"].clear()
    for scene in bpy.data.scenes:
        if _needs_sync(scene):
            sync(scene)


def register():
    bpy.app.handlers.depsgraph_update_post.append(_on_depsgraph_update)
    bpy.app.handlers.load_post.append(_on_load)


def unregister():
    for handlers, function in ((bpy.app.handlers.depsgraph_update_post, _on_depsgraph_update),
                               (bpy.app.handlers.load_post, _on_load)):
        while function in handlers:
            handlers.remove(function)
    _state["last"].clear()
