// The numbers more than one stage needs, written once. Python reads them from freetalker._native
// (ft.MODEL_FPS, ft.GAMMA_MIN, ft.GAMMA_MAX, ft.DEFAULT_GAMMA, ft.DEFAULT_SPEECH_GUIDANCE,
// ft.DEFAULT_SPEECH_SMOOTHING).
//
//   #include "freetalker/base/constants.h"
//   const int frames = int(std::lround(seconds * ft::kModelFps));   // model rows for a span of time
//   if (gamma > ft::kGammaMax) ...                                   // the timeline's limit for γ
#pragma once

namespace ft {

// Every model, dataset, feature row and audio hop runs at this rate (DESIGN §3).
inline constexpr int kModelFps = 20;

// γ per segment (DESIGN §8): 0 = speech only, 1 = text fully, > 1 extrapolates, up to this limit.
inline constexpr double kGammaMin = 0.0;
inline constexpr double kGammaMax = 10.0;
// What a segment that sets no γ gets, in the JSON, the CLI, Python and the add-on. 2.5 with text guidance
// on the noisier steps only (GenerateConfig::text_guidance_from): held-out phrasings in the right family
// 62.9 % of the time against 41.4 % at γ 1, with γ 1's kinetics (docs/MODEL.md, "Text guidance on the
// noisier steps only").
inline constexpr double kDefaultGamma = 2.5;

// How a segment's speech drives the motion when nothing says otherwise (GenerateConfig, eval, the
// add-on's Gestures: Lively): what speech adds to the upper body is strengthened this much (speech
// guidance, guidance.h), and a Gaussian of this σ (20-fps frames) over the frames with speech takes off
// the jitter that brings. On unseen speech this meets four of issue 16's five targets where the plain
// prediction meets one; text-only frames are left alone (docs/CONDITIONS.md, "Speech smoothing").
inline constexpr double kDefaultSpeechGuidance = 3.0;
inline constexpr double kDefaultSpeechSmoothing = 1.6;

}  // namespace ft
