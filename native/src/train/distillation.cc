// Few-step distillation: the teacher's multi-step DDIM walk becomes the student's one-step target
// (distillation.h has the formula and why).
#include "distillation.h"

#include <string>

#include "freetalker/base/error.h"
#include "freetalker/engine/schedule.h"

namespace ft {
namespace {

torch::Tensor on_device(const std::vector<double>& values, const torch::Device& device) {
  return torch::tensor(values, torch::kDouble).to(device, torch::kFloat);
}

void require_same(const std::string& path, const char* what, long long teacher, long long student) {
  if (teacher != student)
    throw Error(path + ": cannot distil from this teacher: its " + what + " is " + std::to_string(teacher) +
                " but the student's is " + std::to_string(student));
}

// A schedule table's value at each window's timestep ([B] int64), shaped to scale [B, N, D].
torch::Tensor scale(const torch::Tensor& table, const torch::Tensor& t) { return table.index_select(0, t).view({-1, 1, 1}); }

// One DDIM (η = 0) step of every window from its timestep `from` to `to` ([B] int64 each), given x̂0.
torch::Tensor ddim_step(const DistillationTeacher& teacher, const torch::Tensor& x, const torch::Tensor& x0_hat,
                        const torch::Tensor& from, const torch::Tensor& to) {
  const torch::Tensor eps =
      (x - scale(teacher.sqrt_alpha_bar, from) * x0_hat) / scale(teacher.sqrt_one_minus, from);
  return scale(teacher.sqrt_alpha_bar, to) * x0_hat + scale(teacher.sqrt_one_minus, to) * eps;
}

// The teacher's x̂0: its text branch, or with `gamma` ([B]) eq. 2's guided mix of its text and ∅
// branches, both in one batched forward (rows without text give the same x̂0 in both).
torch::Tensor teacher_x0(DistillationTeacher& teacher, const torch::Tensor& x, const torch::Tensor& t,
                         const torch::Tensor& text, const torch::Tensor& audio, const torch::Tensor& gamma) {
  if (!gamma.defined()) return teacher.net->forward(x, t, text, audio);
  const auto batch = x.size(0);
  const torch::Tensor both = teacher.net->forward(torch::cat({x, x}), torch::cat({t, t}),
                                                  torch::cat({text, torch::zeros_like(text)}), torch::cat({audio, audio}));
  const torch::Tensor with_text = both.narrow(0, 0, batch), without_text = both.narrow(0, batch, batch);
  const torch::Tensor g = gamma.view({-1, 1, 1});
  return g * with_text + (1.0 - g) * without_text;
}

// The teacher's walk from x_t at t to s in `substeps` equal parts (rounded to whole timesteps), its
// first x̂0 already predicted.
torch::Tensor teacher_walk(DistillationTeacher& teacher, torch::Tensor x, const torch::Tensor& first_x0,
                           const torch::Tensor& t, const torch::Tensor& s, const torch::Tensor& text,
                           const torch::Tensor& audio, const torch::Tensor& gamma) {
  const int64_t parts = teacher.substeps;
  torch::Tensor from = t;
  for (int64_t j = 1; j <= parts; ++j) {
    // round(t − j·(t − s)/parts), exact at j = parts
    const torch::Tensor to = j == parts ? s : (t * (parts - j) + s * j + parts / 2).div(parts, "floor");
    const torch::Tensor x0_hat = j == 1 ? first_x0 : teacher_x0(teacher, x, from, text, audio, gamma);
    x = ddim_step(teacher, x, x0_hat, from, to);
    from = to;
  }
  return x;
}

}  // namespace

void add_guidance_input(ModelBundle& student, double guidance_max) {
  if (student.config.guidance_max > 0) throw Error("distillation: the student already has a γ input");
  DenoiserConfig config = student.config;
  config.guidance_max = guidance_max;
  student.reshape(config);
}

DistillationTeacher load_distillation_teacher(const std::string& path, int student_steps, int substeps,
                                              const ModelBundle& student, const torch::Device& device,
                                              double guidance_max) {
  const ModelBundle bundle = load_model(path);
  const DenoiserConfig& a = bundle.config;
  const DenoiserConfig& b = student.config;
  require_same(path, "motion_dim", a.motion_dim, b.motion_dim);
  require_same(path, "audio_dim", a.audio_dim, b.audio_dim);
  require_same(path, "text_dim", a.text_dim, b.text_dim);
  require_same(path, "diffusion_steps", a.diffusion_steps, b.diffusion_steps);
  if (a.noise_shift != b.noise_shift)
    throw Error(path + ": cannot distil from this teacher: its noise schedule (noise_shift " +
                std::to_string(a.noise_shift) + ") differs from the student's (" + std::to_string(b.noise_shift) + ")");
  if (a.guidance_max > 0)
    throw Error(path + ": cannot distil from this teacher: it is itself a guided student (γ is its input); "
                       "distil from the model it was made from");
  if (!(guidance_max >= 0.0)) throw Error("distillation: guidance_max must be ≥ 0");
  if (!torch::equal(bundle.mean, student.mean) || !torch::equal(bundle.std, student.std))
    throw Error(path + ": cannot distil from this teacher: its motion statistics differ from the student's "
                       "(a student starts as a copy of its teacher; distil into a new file)");
  if (student_steps < 2 || student_steps > a.diffusion_steps)
    throw Error("distillation: the student's steps must lie in [2, " + std::to_string(a.diffusion_steps) + "], got " +
                std::to_string(student_steps));
  if (substeps < 2) throw Error("distillation: substeps (teacher steps per student step) must be at least 2, got " +
                                std::to_string(substeps));
  const std::vector<int> grid = evenly_spaced_timesteps(a.diffusion_steps, student_steps);
  for (std::size_t k = 1; k < grid.size(); ++k) {
    if (grid[k] - grid[k - 1] < substeps)
      throw Error("distillation: " + std::to_string(student_steps) + " student steps leave fewer than " +
                  std::to_string(substeps) + " timesteps per step for the teacher's substeps");
  }

  DistillationTeacher teacher;
  teacher.net = bundle.denoiser;
  teacher.net->to(device);
  teacher.net->eval();
  for (torch::Tensor& p : teacher.net->parameters()) p.set_requires_grad(false);
  teacher.path = path;
  teacher.student_steps = student_steps;
  teacher.substeps = substeps;
  teacher.grid = torch::tensor(std::vector<int64_t>(grid.begin(), grid.end()), torch::kInt64).to(device);
  const NoiseSchedule schedule = a.noise_schedule();
  teacher.sqrt_alpha_bar = on_device(schedule.sqrt_alphas_cumprod, device);
  teacher.sqrt_one_minus = on_device(schedule.sqrt_one_minus_alphas_cumprod, device);
  teacher.guidance_max = guidance_max;
  return teacher;
}

torch::Tensor distillation_loss(Denoiser& student, DistillationTeacher& teacher, const torch::Tensor& x0,
                                const torch::Tensor& text, const torch::Tensor& audio, const torch::Tensor& mask) {
  const auto batch = x0.size(0);
  const auto long_options = torch::TensorOptions().dtype(torch::kLong).device(x0.device());
  // Student step k ∈ [1, steps − 1] goes from grid[k] to grid[k − 1]. k = 0 (t = 0) returns x̂0 itself:
  // its target is the teacher's own x̂0 there, so the shared weights do not drift on the output step.
  const torch::Tensor k = torch::randint(0, teacher.student_steps, {batch}, long_options);
  const torch::Tensor t = teacher.grid.index_select(0, k);
  const torch::Tensor s = teacher.grid.index_select(0, (k - 1).clamp_min(0));
  const torch::Tensor x_t =
      scale(teacher.sqrt_alpha_bar, t) * x0 + scale(teacher.sqrt_one_minus, t) * torch::randn_like(x0);
  // Guidance-aware: each window's γ; the student's γ input is 1 where the window has no text (∅).
  torch::Tensor gamma, student_gamma;
  if (teacher.guidance_max > 0) {
    gamma = torch::rand({batch}, x0.options()) * teacher.guidance_max;
    const torch::Tensor has_text = text.abs().amax(1).gt(0);
    student_gamma = torch::where(has_text, gamma, torch::ones_like(gamma));
  }

  torch::Tensor target;
  {
    torch::NoGradGuard no_grad;
    const torch::Tensor first_x0 = teacher_x0(teacher, x_t, t, text, audio, gamma);
    const torch::Tensor x_s = teacher_walk(teacher, x_t, first_x0, t, s, text, audio, gamma);
    // For k = 0 (t = s = 0) the walk stands still and the step's denominator is 0: those rows take
    // the teacher's x̂0 instead, through a denominator of 1 so nothing divides by zero.
    const torch::Tensor last = k.eq(0).view({-1, 1, 1});
    const torch::Tensor c = scale(teacher.sqrt_one_minus, s) / scale(teacher.sqrt_one_minus, t);
    const torch::Tensor denominator = scale(teacher.sqrt_alpha_bar, s) - c * scale(teacher.sqrt_alpha_bar, t);
    const torch::Tensor stepped = (x_s - c * x_t) / torch::where(last, torch::ones_like(denominator), denominator);
    target = torch::where(last, first_x0, stepped);
  }
  const torch::Tensor x0_hat = student->forward(x_t, t, text, audio, student_gamma);
  const torch::Tensor per_value = (x0_hat - target).square();
  return (per_value * mask).sum() / (mask.sum() * static_cast<double>(x0.size(2)));
}

}  // namespace ft
