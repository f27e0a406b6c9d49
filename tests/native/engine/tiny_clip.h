// A tiny CLIP stand-in for tests: a BPE file with a handful of merges and a TorchScript "tower" that
// embeds tokens and mean-pools them (the interface TextEncoder::clip expects).
#pragma once

#include <torch/script.h>

#include <filesystem>
#include <fstream>
#include <string>

#include "freetalker/conditions/clip_tokenizer.h"

namespace ft_test {

// A BPE file with a handful of merges, and a "tower" that embeds tokens and mean-pools them.
struct TinyClip {
  std::string tower, bpe;
};
inline TinyClip write_tiny_clip(const std::filesystem::path& dir, int width = 512) {
  TinyClip files{(dir / "tower.pt").string(), (dir / "bpe.txt").string()};
  std::ofstream(files.bpe) << "#version: 0.2\nw a\nl k</w>\nwa lk</w>\nt h\nth e</w>\na n\n";
  const int vocab = ft::ClipTokenizer::load(files.bpe).vocab_size();
  torch::manual_seed(5);
  torch::jit::Module m("TinyClipText");
  m.register_parameter("embedding", torch::randn({vocab, width}), false);
  m.define(R"(
def forward(self, tokens):
    x = torch.embedding(self.embedding, tokens)
    eot = tokens.argmax(dim=-1)
    return x.mean(dim=1) + x[torch.arange(x.size(0)), eot]
)");
  m.save(files.tower);
  return files;
}

}  // namespace ft_test
