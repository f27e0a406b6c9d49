// DoubleTake: chaining rules, reproducibility, windows and streaming, progress and cancel. (Seam
// quality needs a trained model: tests/native/engine/test_seams.cc.)
#include "freetalker/engine/double_take.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cmath>

#include "engine/tiny_model.h"
#include "freetalker/base/error.h"
#include "freetalker/engine/model_file.h"
#include "test_support.h"

namespace {

namespace fs = std::filesystem;

ft::Denoiser tiny_net(int max_frames = 120) {
  ft::DenoiserConfig c = tiny_denoiser_config(1, max_frames, 100);
  c.audio_dim = 1133;
  c.text_dim = 8;
  torch::manual_seed(2);
  ft::Denoiser net(c);
  net->eval();
  return net;
}

std::vector<ft::TakeClip> chain(const std::vector<int>& lengths, int h = 20) {
  std::vector<ft::TakeClip> clips;
  int start = 0;
  for (size_t i = 0; i < lengths.size(); ++i) {
    ft::TakeClip c;
    c.start = start;
    c.length = lengths[i];
    c.seed = 100 + i;
    clips.push_back(c);
    start += lengths[i] - h;
  }
  return clips;
}

int total_of(const std::vector<ft::TakeClip>& clips) { return clips.back().start + clips.back().length; }

ft::DoubleTakeConfig fast_config() {
  ft::DoubleTakeConfig c;
  c.sampler.steps = 10;
  c.sampler.method = ft::SamplerMethod::ddim;
  return c;
}

}  // namespace

TEST(DoubleTake, UnfoldsToTheTimelineLengthWithSharedHandshakes) {
  ft::Denoiser net = tiny_net();
  const auto clips = chain({100, 90, 120, 80});
  const torch::Tensor audio = torch::zeros({total_of(clips), 1133});
  std::vector<double> fractions;
  ft::DoubleTakeHooks hooks;
  hooks.progress = [&](const ft::DoubleTakeProgress& p) { fractions.push_back(p.fraction); };
  ft::DoubleTakeConfig config = fast_config();
  config.max_batch = 3;  // two batches in the first take: the boundary copy is exercised
  const torch::Tensor out = ft::double_take(net, ft::NoiseSchedule::cosine(100), clips, audio, config, hooks);
  EXPECT_EQ(out.sizes(), (std::vector<int64_t>{total_of(clips), 659}));
  EXPECT_TRUE(torch::isfinite(out).all().item<bool>());
  ASSERT_FALSE(fractions.empty());
  EXPECT_TRUE(std::is_sorted(fractions.begin(), fractions.end()));
  EXPECT_DOUBLE_EQ(fractions.back(), 1.0);
  // Two windows of ≤ 3 clips, each: a first take (10 steps) and the second take of its transitions (9).
  EXPECT_EQ(fractions.size(), size_t(10 * 2 + 9 * 2));
}

TEST(DoubleTake, StreamsFinishedRowsWindowByWindow) {
  ft::Denoiser net = tiny_net();
  const auto clips = chain({100, 90, 120, 80, 100, 110, 90});
  const int total = total_of(clips);
  const torch::Tensor audio = torch::randn({total, 1133});
  ft::DoubleTakeConfig config = fast_config();
  config.max_batch = 2;
  const auto schedule = ft::NoiseSchedule::cosine(100);
  const torch::Tensor whole = ft::double_take(net, schedule, clips, audio, config);

  struct Emitted {
    int from, rows, audio_requests_before;
  };
  std::vector<Emitted> emitted;
  int audio_requests = 0, largest_request = 0;
  torch::Tensor joined = torch::zeros({total, 659});
  ft::DoubleTakeIo io;
  io.total = total;
  io.audio = [&](int from, int count) {
    ++audio_requests;
    largest_request = std::max(largest_request, count);
    return audio.narrow(0, from, count);
  };
  io.emit = [&](int from, const torch::Tensor& rows) {
    emitted.push_back({from, int(rows.size(0)), audio_requests});
    joined.narrow(0, from, rows.size(0)).copy_(rows);
  };
  ft::double_take(net, schedule, clips, io, config);
  EXPECT_TRUE(torch::equal(joined, whole)) << "streaming and the whole-tensor form give the same motion";
  ASSERT_EQ(emitted.size(), clips.size());  // one call per clip, in order, contiguous
  int at = 0;
  for (const Emitted& e : emitted) {
    EXPECT_EQ(e.from, at);
    at += e.rows;
  }
  EXPECT_EQ(at, total);
  // The first clip is out before the last window asked for its speech: nothing waits for the whole talk.
  EXPECT_LT(emitted.front().audio_requests_before, audio_requests / 2);
  EXPECT_LE(largest_request, 120);
}

TEST(DoubleTake, SeededForAGivenBatchSize) {
  ft::Denoiser net = tiny_net();
  const auto clips = chain({100, 100, 100});
  const torch::Tensor audio = torch::randn({total_of(clips), 1133});
  ft::DoubleTakeConfig one = fast_config(), all = fast_config();
  one.max_batch = 1;
  all.max_batch = 8;
  const auto schedule = ft::NoiseSchedule::cosine(100);
  const torch::Tensor a = ft::double_take(net, schedule, clips, audio, all);
  const torch::Tensor b = ft::double_take(net, schedule, clips, audio, all);
  EXPECT_TRUE(torch::equal(a, b)) << "same seeds → same motion";
  // One clip per batch: every handshake crosses a batch boundary (one-sided), still seeded.
  const torch::Tensor c = ft::double_take(net, schedule, clips, audio, one);
  EXPECT_EQ(c.sizes(), a.sizes());
  EXPECT_TRUE(torch::equal(c, ft::double_take(net, schedule, clips, audio, one)));
  auto reseeded = clips;
  reseeded[1].seed = 999;
  EXPECT_FALSE(torch::allclose(ft::double_take(net, schedule, reseeded, audio, all), a));
}

TEST(DoubleTake, RejectsBrokenChainsAndCancels) {
  ft::Denoiser net = tiny_net();
  const auto schedule = ft::NoiseSchedule::cosine(100);
  auto clips = chain({100, 100});
  const torch::Tensor audio = torch::zeros({total_of(clips), 1133});
  auto broken = clips;
  broken[1].start += 1;
  ft_test::expect_error([&] { ft::double_take(net, schedule, broken, torch::zeros({total_of(broken), 1133}), fast_config()); },
                        "clip 1 starts at frame 81, expected 80");
  ft_test::expect_error([&] { ft::double_take(net, schedule, chain({100, 60}), torch::zeros({140, 1133}), fast_config()); },
                        "clip 1 is shorter than DoubleTake's minimum");
  ft_test::expect_error([&] { ft::double_take(net, schedule, chain({100, 130}), torch::zeros({210, 1133}), fast_config()); },
                        "clip 1 has 130 frames; the model takes 1–120");
  ft_test::expect_error([&] { ft::double_take(net, schedule, clips, torch::zeros({10, 1133}), fast_config()); },
                        "the clips end at frame 180 but the audio has 10 frames");
  std::atomic<bool> cancel{false};
  ft::DoubleTakeHooks hooks;
  hooks.cancel = &cancel;
  hooks.progress = [&](const ft::DoubleTakeProgress& p) {
    if (p.take == 2) cancel = true;
  };
  EXPECT_THROW(ft::double_take(net, schedule, clips, audio, fast_config(), hooks), ft::Cancelled);
  // A single clip needs no second take.
  const torch::Tensor single = ft::double_take(net, schedule, chain({50}), torch::zeros({50, 1133}), fast_config());
  EXPECT_EQ(single.size(0), 50);
}
