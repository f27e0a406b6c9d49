// Reproducible random streams from one seed, shared by the engine (training, generate, DoubleTake) and the
// torch-free core (dataset splits, the choreographer's per-clip seeds).
//
//   std::mt19937_64 rng(ft::mix_seed(timeline_seed, clip_index));   // clip i's stream, whatever N or threads
#pragma once

#include <cstdint>

namespace ft {

// Seeds are in [0, 2^63): every front end (timeline JSON, CLI, Python's int, the add-on's fields) can
// hold them exactly, so the same number always means the same motion. Larger ones are refused.
inline constexpr std::uint64_t kMaxSeed = (std::uint64_t(1) << 63) - 1;

// splitmix64 of seed + φ·(stream + 1): independent, reproducible random streams from one seed (a
// resumed training run keyed by its first step, a generated clip by its index, a second take by a tag).
std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t stream);

}  // namespace ft
