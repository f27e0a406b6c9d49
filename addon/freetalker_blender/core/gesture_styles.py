"""The Gestures setting: how strongly a segment's speech drives the motion (docs/ADDON.md, "In the UI").

"As trained" samples speech as the model hears it. "Lively" strengthens what speech adds to the upper
body (speech guidance, docs/CONDITIONS.md) and smooths the finished motion to take off the jitter that
guidance brings: with the bundled default model the hands on unseen speech move at 0.82× real speed
instead of 0.51×, body jerk 1.26× real instead of 4.9×, but the feet slide in 3.0 % of steps instead of
1.8 % on the held-out clips (measured in docs/CONDITIONS.md, "On the current default").
Text-only segments get the smoothing, not the guidance (they have no speech to strengthen), so they
move a little less.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class GestureStyle:
    speech_guidance: float   # GenerateConfig::speech_guidance: 1 = off
    smoothing: float         # σ (20-fps frames) of the Gaussian over the finished motion


STYLES = {
    "AS_TRAINED": GestureStyle(speech_guidance=1.0, smoothing=0.0),
    "LIVELY": GestureStyle(speech_guidance=4.0, smoothing=1.6),
}


def sampling_options(style: str, model_smoothing: float = 0.0) -> GestureStyle:
    """The speech guidance and smoothing a Generate runs with: the style's, and at least the smoothing a
    distilled model's card asks for (sampling_presets.Sampling.smoothing)."""
    if style not in STYLES:
        raise ValueError(f"Gestures: unknown style {style!r} (one of {', '.join(STYLES)})")
    chosen = STYLES[style]
    return GestureStyle(chosen.speech_guidance, max(chosen.smoothing, float(model_smoothing)))
