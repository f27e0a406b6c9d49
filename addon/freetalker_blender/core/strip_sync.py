"""Sequencer strips → segment list: what the user's moves, trims, splits, duplicates and deletions mean.

Each segment is shown by one strip per *part*: its text part (a text strip showing the prompt, or a
colour strip for an idle segment) and its audio part (the sound strip, or a colour placeholder where
no sound strip can be made). Every strip carries its segment's stable id and the frames it was last
written with, so a change is read as a difference from what the add-on wrote: a move shifts both ends,
a trim one end, a split leaves two strips of one id (the second becomes a new segment), a duplicate
likewise, and a segment none of whose strips are left is deleted. Reading differences, not absolute
frames, is what keeps a segment longer than its speech (the sound strip ends with the audio) intact.

bpy-free: the Blender side (blender/sequencer_strips.py) reads strips into `StripState`s and writes
the result back; the rules live here and are unit-tested.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Callable, Optional

TEXT_PART = "text"
AUDIO_PART = "audio"


@dataclass(frozen=True)
class StripState:
    """One of the add-on's strips as the shell found it."""
    key: int                      # the shell's handle for the strip (its position in the list it read)
    uid: str                      # the id of the segment it shows
    part: str                     # TEXT_PART or AUDIO_PART
    start: int                    # first frame shown (frame_final_start)
    end: int                      # frame after the last one (frame_final_end)
    written_start: int            # ... as the add-on last wrote them
    written_end: int
    text: str = ""                # a text strip's text ("" for colour strips)
    written_text: Optional[str] = None  # ... as last written (None: unknown, the strip's text counts)
    offset: Optional[int] = None  # frames trimmed off a sound strip's start; None for colour/text strips
    written_offset: Optional[int] = None

    @property
    def start_shift(self) -> int:
        return self.start - self.written_start

    @property
    def end_shift(self) -> int:
        return self.end - self.written_end

    @property
    def changed(self) -> bool:
        return self.start_shift != 0 or self.end_shift != 0 or self.offset != self.written_offset


@dataclass
class Reconciled:
    segments: list                # [(uid, Segment)] in list order, new segments right after their source
    retag: dict                   # strip key → the new segment's uid (the copies a split or duplicate made)
    source: dict                  # new uid → uid of the segment it was copied from


def text_part_needed(segment) -> bool:
    """Text segments and idle ones (neither text nor audio) are shown on the text channel."""
    return segment.has_text or not segment.has_audio


def reconcile(segments, strips, fps: float, new_uid: Callable[[], str]) -> Reconciled:
    """The segment list after the user's edits of the strips.

    `segments` is [(uid, Segment)]: uid "" means never shown yet (kept, given an id). Strips whose id
    names no segment are left out here (the shell removes them as stale).
    """
    by_uid: dict = {}
    for strip in strips:
        by_uid.setdefault(strip.uid, []).append(strip)
    out = Reconciled([], {}, {})
    for uid, segment in segments:
        if not uid:
            out.segments.append((new_uid(), segment))
            continue
        mine = by_uid.get(uid, [])
        if mine:  # no strips left: the user deleted the segment
            _follow_strips(uid, segment, mine, fps, new_uid, out)
    return out


def _follow_strips(uid, segment, mine, fps, new_uid, out):
    texts = sorted((s for s in mine if s.part == TEXT_PART), key=_closeness)
    audios = sorted((s for s in mine if s.part == AUDIO_PART), key=_closeness)
    kept = _without_deleted_parts(segment, texts, audios)
    if kept is None:
        return
    primary = texts or audios
    original, copies = primary[0], primary[1:]
    partner = (audios if primary is texts else texts)[:1]
    moved = original if original.changed or not partner or not partner[0].changed else partner[0]
    out.segments.append((uid, _moved(kept, moved, texts[0] if texts else None, fps)))
    for copy in copies:  # a split's other half or a duplicate: a new segment with the same settings
        copy_uid = new_uid()
        out.retag[copy.key] = copy_uid
        out.source[copy_uid] = uid
        out.segments.append((copy_uid, _moved(kept, copy, copy if copy.part == TEXT_PART else None, fps)))


def _closeness(strip):
    """The strip that moved least is the original; a split's left half keeps its start."""
    return abs(strip.start_shift), strip.start, strip.key


def _without_deleted_parts(segment, texts, audios):
    """The segment minus the parts whose strips the user deleted; None when nothing is left."""
    if not texts and not audios:
        return None
    if text_part_needed(segment) and not texts:
        if not segment.has_text and not segment.has_audio:
            return None  # an idle segment's only strip is gone
        segment = dataclasses.replace(segment, text="")
    if segment.has_audio and not audios:
        if not text_part_needed(segment):
            return None
        segment = dataclasses.replace(segment, audio="", audio_offset=0.0)
    return segment


def _moved(segment, strip, text_strip, fps):
    """`segment` with `strip`'s change applied (shifts of its ends, trimmed speech), and its text."""
    start = segment.start_frame + strip.start_shift
    end = segment.end_frame + strip.end_shift
    offset = segment.audio_offset
    if strip.offset is not None and strip.written_offset is not None:
        offset += (strip.offset - strip.written_offset) / fps     # a sound strip says how much speech it skips
    elif strip.start_shift and not strip.end_shift:
        offset += strip.start_shift / fps  # start trimmed (a split's right half): the speech stays in place
    retyped = text_strip is not None and text_strip.text != text_strip.written_text  # edited in the Sequencer
    text = text_strip.text if retyped and segment.has_text else segment.text
    return dataclasses.replace(segment, start_frame=start, end_frame=end, text=text,
                               audio_offset=max(0.0, offset) if segment.has_audio else segment.audio_offset)
