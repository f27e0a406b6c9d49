// The torch-free baseline of evaluation.h: nearest-neighbour retrieval from the train split (baseline (b);
// baseline (a), the untrained network, is in engine/eval_subjects.h).
//
//   ft::TrainingDataset train = ft::TrainingDataset::load("data/default", "train");
//   ft::EvalSubject nearest = ft::nearest_neighbour_subject(train);
#pragma once

#include "freetalker/data/training_dataset.h"
#include "freetalker/eval/evaluation.h"

namespace ft {

// Baseline (b): retrieval. A request with text (and γ ≥ ½ when it also has speech) gets the train clip
// whose captions share the most words with it (Jaccard of stemmed tokens); a speech request gets the
// train speech clip whose audio is nearest (mean and std of the MFCC, energy and pitch columns). Among
// clips long enough, else the longest; the first `frames` rows. Timelines: the retrieved clips joined.
EvalSubject nearest_neighbour_subject(const TrainingDataset& train);

}  // namespace ft
