"""The Gestures setting: how strongly a segment's speech drives the motion (docs/ADDON.md, "In the UI").

"Lively" (the default) strengthens what speech adds to the upper body (speech guidance) and smooths the
frames with speech to take off the jitter that guidance brings (speech smoothing, docs/CONDITIONS.md):
the engine's own defaults (ft.DEFAULT_SPEECH_GUIDANCE and ft.DEFAULT_SPEECH_SMOOTHING; a test checks they
agree). With the bundled default model the body jerk on unseen speech is 1.2× real's and the hands move
at four fifths of real speed, where "As trained" (speech as the model hears it) gives jerk 5.6× real's
and two thirds of real hand speed. Text-only segments are the same either way.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class GestureStyle:
    speech_guidance: float   # GenerateConfig::speech_guidance: 1 = off
    speech_smoothing: float  # GenerateConfig::speech_smoothing: σ (20-fps frames) over the frames with speech
    smoothing: float = 0.0   # GenerateConfig::smoothing: σ over the whole motion (a distilled model's own)


DEFAULT = "LIVELY"
STYLES = {
    "AS_TRAINED": GestureStyle(speech_guidance=1.0, speech_smoothing=0.0),
    "LIVELY": GestureStyle(speech_guidance=3.0, speech_smoothing=1.6),
}


def sampling_options(style: str, model_smoothing: float = 0.0) -> GestureStyle:
    """The speech guidance and smoothing a Generate runs with: the style's, and over the whole motion the
    smoothing a distilled model's card asks for (sampling_presets.Sampling.smoothing)."""
    if style not in STYLES:
        raise ValueError(f"Gestures: unknown style {style!r} (one of {', '.join(STYLES)})")
    chosen = STYLES[style]
    return GestureStyle(chosen.speech_guidance, chosen.speech_smoothing, float(model_smoothing))
