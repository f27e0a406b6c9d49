"""Timeline segments as the add-on holds them (scene frames), and their validation before generating.

A segment covers the half-open scene-frame range [start_frame, end_frame) and says what the speaker
does there: a text prompt, a speech file (from `audio_offset` seconds in), or both, with the text
guidance weight γ and an optional seed (docs/TIMELINE.md). Validation mirrors the native timeline
checks but speaks the animator's language: segments numbered from 1 as the list shows them, frames
instead of seconds. Errors block Generate; warnings (unknown words, idle segments) are shown only.
"""
from __future__ import annotations

import os
import dataclasses
from dataclasses import dataclass
from typing import Callable, Optional


@dataclass
class Segment:
    start_frame: int
    end_frame: int
    text: str = ""
    audio: str = ""               # absolute path (the shell resolves Blender's // paths)
    audio_offset: float = 0.0     # seconds into the audio file
    gamma: float = 1.0
    seed: Optional[int] = None
    # Walk to a mark (docs/TIMELINE.md): the timeline JSON's "arrive", "arrive_in", "arrive_facing" keys.
    arrive: Optional[dict] = None

    @property
    def has_text(self) -> bool:
        return bool(self.text.strip())

    @property
    def has_audio(self) -> bool:
        return bool(self.audio.strip())


@dataclass
class Problem:
    segment: Optional[int]        # 0-based list position, None for the whole timeline
    field: str
    message: str
    severity: str = "error"       # "error" blocks Generate, "warning" is only shown
    words: list = dataclasses.field(default_factory=list)

    def __str__(self) -> str:
        where = "timeline" if self.segment is None else f"segment {self.segment + 1}"
        return f"{where}: {self.message}"


def label(segment: Segment, index: int) -> str:
    """How the UI names a segment in messages: its number and the start of its prompt or audio file."""
    what = segment.text.strip() or os.path.basename(segment.audio) or "idle"
    if len(what) > 32:
        what = what[:29] + "…"
    return f"{index + 1} ({what})"


def validate(segments, fps: float, origin_frame: int = 0,
             unknown_words: Optional[Callable[[str], list]] = None,
             gamma_range: Optional[tuple] = None) -> list:
    """All problems of a segment list, errors first in list order, then warnings.

    `origin_frame` is the scene frame where the timeline's 0 s lies (the scene's start frame);
    `unknown_words(prompt)` reports words the model's text encoder has never seen (optional);
    `gamma_range` is the native timeline's (ft.GAMMA_MIN, ft.GAMMA_MAX), checked when given.
    """
    problems = []
    if not fps or fps <= 0:
        problems.append(Problem(None, "fps", f"the scene frame rate must be positive, got {fps}"))
    if not segments:
        problems.append(Problem(None, "segments", "no segments: add one from the frame range, a sound strip or by hand"))
    for i, s in enumerate(segments):
        if s.end_frame <= s.start_frame:
            problems.append(Problem(i, "end_frame",
                                    f"ends at frame {s.end_frame}, not after its start {s.start_frame}"))
        if s.start_frame < origin_frame:
            problems.append(Problem(i, "start_frame", f"starts at frame {s.start_frame}, before the scene's start "
                                                       f"frame {origin_frame} (the timeline's 0 s)"))
        if gamma_range is not None and not gamma_range[0] <= s.gamma <= gamma_range[1]:
            problems.append(Problem(i, "gamma", f"γ must be in [{gamma_range[0]:g}, {gamma_range[1]:g}], got {s.gamma:g}"))
        if s.seed is not None and s.seed < 0:
            problems.append(Problem(i, "seed", f"the seed must be a non-negative integer, got {s.seed}"))
        if s.audio_offset < 0:
            problems.append(Problem(i, "audio_offset", f"the audio offset must be >= 0 s, got {s.audio_offset:g}"))
        if s.has_audio and not os.path.isfile(s.audio):
            problems.append(Problem(i, "audio", f'audio file "{s.audio}" not found'))
    order = sorted(range(len(segments)), key=lambda i: (segments[i].start_frame, i))
    for before, after in zip(order, order[1:]):
        a, b = segments[before], segments[after]
        if b.start_frame < a.end_frame:
            problems.append(Problem(after, "start_frame",
                                    f"frames [{b.start_frame}, {b.end_frame}) overlap segment {before + 1} "
                                    f"[{a.start_frame}, {a.end_frame})"))
    for i, s in enumerate(segments):
        if not s.has_text and not s.has_audio:
            problems.append(Problem(i, "text", "no text and no audio: generated as an idle stretch", "warning"))
        if s.has_text and unknown_words is not None:
            words = list(unknown_words(s.text))
            if words:
                problems.append(Problem(i, "text", "the model has never seen: " + ", ".join(words), "warning",
                                        words=words))
        if s.has_audio is False and s.audio_offset > 0:
            problems.append(Problem(i, "audio_offset", "an audio offset without an audio file is ignored", "warning"))
    return problems


def errors(problems) -> list:
    return [p for p in problems if p.severity == "error"]

