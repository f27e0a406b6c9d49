// The numbers more than one stage needs, written once. Python reads them from freetalker._native
// (ft.MODEL_FPS, ft.GAMMA_MIN, ft.GAMMA_MAX, ft.DEFAULT_GAMMA).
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

}  // namespace ft
