"""Segment list → the timeline JSON dict of docs/TIMELINE.md, and the generated motion's frames back to the scene.

Scene frame `origin_frame` (the scene's start frame) is the timeline's 0 s; motion frame i lands on
scene frame origin_frame + i. Segments keep their list order in the JSON, so the native report and
errors name them by the same positions as the UI list.
"""
from __future__ import annotations

import json
import math

# The timeline keys of a segment's mark (docs/TIMELINE.md, "Walking to a mark").
ARRIVAL_KEYS = ("arrive", "arrive_in", "arrive_facing")


def build_timeline(segments, fps: float, origin_frame: int = 0, seed: int = 0) -> dict:
    """The timeline dict for `freetalker.generate` / `freetalker.load_timeline` (frames relative to the origin)."""
    out = []
    for s in segments:
        entry = {"start_frame": int(s.start_frame - origin_frame), "end_frame": int(s.end_frame - origin_frame),
                 "gamma": float(s.gamma)}
        if s.has_text:
            entry["text"] = s.text.strip()
        if s.has_audio:
            entry["audio"] = s.audio
            if s.audio_offset > 0:
                entry["audio_offset"] = float(s.audio_offset)
        if s.seed is not None:
            entry["seed"] = int(s.seed)
        if s.arrive:
            entry.update(s.arrive)
        out.append(entry)
    return {"fps": float(fps), "seed": int(seed), "segments": out}


def timeline_frames(segments, origin_frame: int = 0) -> int:
    """Frames the generated motion will have: from the origin to the end of the last segment."""
    return max((s.end_frame for s in segments), default=origin_frame) - origin_frame


def transition_regions(report_transitions, fps: float, origin_frame: int = 0) -> list:
    """The frames DoubleTake blended where one segment (or gap) hands over to the next, from the
    report's `transitions` (seconds): [(first scene frame, end frame (exclusive), before, after)].

    Handovers between two clips of the same segment are left out: they are seams inside one take of
    one prompt, not transitions the animator placed."""
    out = []
    for t in report_transitions:
        before, after = int(t["before"]), int(t["after"])
        if before == after:
            continue
        first = origin_frame + seconds_to_frame(t["begin"], fps)
        end = max(origin_frame + seconds_to_frame(t["end"], fps), first + 1)
        out.append((first, end, before, after))
    return out


def seconds_to_frame(seconds: float, fps: float) -> int:
    """The nearest frame to a time, halves rounding up (the native planner's rule), not Python's to-even."""
    return int(math.floor(float(seconds) * fps + 0.5))


def segments_from_seconds(timeline: dict, fps: float, origin_frame: int = 0):
    """A timeline as `freetalker.load_timeline` returns it → Segment list in scene frames.

    The native loader is the one parser of the JSON (schema, unknown keys, frames vs seconds, audio
    paths); what it returns is in seconds, so this is the one conversion to frames: at the scene's
    `fps`, 0 s on scene frame `origin_frame`.
    """
    from .segments import Segment

    out = []
    for entry in timeline["segments"]:
        out.append(Segment(origin_frame + seconds_to_frame(entry["start"], fps),
                           origin_frame + seconds_to_frame(entry["end"], fps), entry.get("text", ""),
                           entry.get("audio", ""), float(entry.get("audio_offset", 0.0)),
                           float(entry.get("gamma", 1.0)), entry.get("seed"),
                           {k: entry[k] for k in ARRIVAL_KEYS if k in entry} or None))
    return out


def stored_keys(timeline: dict, fps: float, origin_frame: int = 0) -> list:
    """A loaded timeline's "keys" → [(scene frame, the key's JSON without its time)], as the add-on stores
    kept poses (core/pose_keys.timeline_keys is the way back)."""
    out = []
    for key in timeline.get("keys", []):
        data = {k: key[k] for k in ("rotations", "translation", "ease") if k in key}
        out.append((origin_frame + seconds_to_frame(key["time"], fps), json.dumps(data)))
    return out
