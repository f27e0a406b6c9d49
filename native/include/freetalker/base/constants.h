// The numbers more than one stage needs, written once. Python reads them from freetalker._native
// (ft.MODEL_FPS, ft.GAMMA_MIN, ft.GAMMA_MAX).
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

}  // namespace ft
