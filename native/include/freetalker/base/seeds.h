// Reproducible random streams from one seed, shared by the engine (training, generate, DoubleTake) and the
// torch-free core (dataset splits, the choreographer's per-clip seeds).
//
//   std::mt19937_64 rng(ft::mix_seed(timeline_seed, clip_index));   // clip i's stream, whatever N or threads
#pragma once

#include <cstdint>

namespace ft {

// splitmix64 of seed + φ·(stream + 1): independent, reproducible random streams from one seed (a
// resumed training run keyed by its first step, a generated clip by its index, a second take by a tag).
std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t stream);

}  // namespace ft
