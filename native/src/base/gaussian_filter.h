// Internal: 1-D Gaussian smoothing along time with edge replication, matching
// scipy.ndimage.gaussian_filter1d(x, sigma, axis=0, mode='nearest', truncate=4.0) which HumanML3D uses.
#pragma once

#include <algorithm>
#include <cmath>
#include <vector>

#include "freetalker/base/types.h"

namespace ft::detail {

inline std::vector<Vec3> gaussian_smooth(const std::vector<Vec3>& x, double sigma) {
  if (sigma <= 0.0 || x.empty()) return x;
  const int radius = static_cast<int>(4.0 * sigma + 0.5);
  std::vector<double> w(2 * radius + 1);
  double total = 0.0;
  for (int k = -radius; k <= radius; ++k) total += (w[k + radius] = std::exp(-0.5 * k * k / (sigma * sigma)));
  for (double& v : w) v /= total;
  const int n = static_cast<int>(x.size());
  std::vector<Vec3> out(n, Vec3::Zero());
  for (int t = 0; t < n; ++t)
    for (int k = -radius; k <= radius; ++k) out[t] += w[k + radius] * x[std::clamp(t + k, 0, n - 1)];
  return out;
}

}  // namespace ft::detail
