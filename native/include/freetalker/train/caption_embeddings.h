// Caption embeddings for training with a frozen text encoder (minilm, clip): the encoder reads a caption
// the same way at every step, so each distinct caption is embedded once and the windows take their
// text rows from that table, as they do from a dataset's precomputed text rows.
//
//   ft::TextEncoder minilm = ft::TextEncoder::minilm();
//   ft::CaptionEmbeddingReport r = ft::attach_caption_embeddings(data, minilm, "data/corpus");
//   // every clip: clip.text = one row per caption; data.text_dim = 384
//   // r.cached + r.computed = distinct captions; r.file = data/corpus/caption_embeddings/minilm-all-MiniLM-L6-v2.npy
//
// The table is cached beside the dataset (caption_embeddings/<encoder>.npy + .json with the captions in
// row order), extended when new captions appear and rebuilt when the encoder gives other values for a
// cached caption. A read-only dataset folder still trains: the table is then computed and not kept.
#pragma once

#include <string>

#include "freetalker/data/training_dataset.h"
#include "freetalker/engine/text_encoder.h"

namespace ft {

struct CaptionEmbeddingReport {
  int cached = 0;     // distinct captions read from the cache
  int computed = 0;   // distinct captions encoded in this run
  std::string file;   // the cache's .npy ("" when it could not be written)
  std::string note;   // why the cache was rebuilt or not written, else ""
};

CaptionEmbeddingReport attach_caption_embeddings(TrainingDataset& data, TextEncoder& encoder, const std::string& dataset_dir);

// The distinct captions of the clips, in first-seen order.
std::vector<std::string> distinct_captions(const TrainingDataset& data);

}  // namespace ft
