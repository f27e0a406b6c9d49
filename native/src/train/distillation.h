// Few-step distillation (issue 20; internal to train/): a student learns to take in ONE DDIM step what
// its teacher takes in `substeps` DDIM steps, on the student's own step grid — progressive distillation
// (Salimans & Ho 2022) for the x̂0-predicting denoiser. TrainerConfig::distill_from turns it on:
//
//   ft::DistillationTeacher teacher = ft::load_distillation_teacher("default.ftm", 10, 4, student, device);
//   torch::Tensor loss = ft::distillation_loss(student_net, teacher, x0, text, audio, mask);
//
// The student's grid is the sampler's own: evenly_spaced_timesteps(diffusion_steps, steps), walked by
// DDIM (η = 0), so `generate --steps 10 --method ddim` takes exactly the steps the student learnt. For a
// student step t → s the teacher walks t → … → s in `substeps` equal parts (any timestep: it is trained
// on all of them), and the student's target is the x̂0 that makes its single DDIM step land where the
// teacher's walk did:  x̂0* = (x_s − c·x_t) / (√ᾱ_s − c·√ᾱ_t),  c = √(1−ᾱ_s) / √(1−ᾱ_t).
// The teacher sees the same conditions as the student (its own text branch or ∅, the window's speech),
// so text guidance (eq. 2) still mixes the student's two branches at sampling time.
//
// Guidance-aware (guidance_max > 0; Meng et al. 2023, "On distillation of guided diffusion models"):
// per-branch students lose the difference between their branches that guidance amplifies (measured:
// at γ 2.5 a per-branch student acts half as often as its teacher). Here each window draws γ ~ U[0,
// guidance_max], the teacher walks GUIDED, x̂0 = γ·D(c) + (1 − γ)·D(∅) at every substep, and the
// student — grown a γ input (DenoiserConfig::guidance_max, zero-initialised) — learns that walk in one
// pass with γ as its input (windows without text: γ input 1, their walk has one branch anyway).
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

#include "freetalker/engine/denoiser.h"
#include "freetalker/engine/model_file.h"

namespace ft {

struct DistillationTeacher {
  Denoiser net{nullptr};          // eval mode, no gradients
  std::string path;
  int student_steps = 0;          // DDIM steps the student is made for
  int substeps = 2;               // teacher DDIM steps per student step
  torch::Tensor grid;             // [student_steps] int64 network timesteps, ascending (grid[0] = 0)
  torch::Tensor sqrt_alpha_bar;   // [diffusion_steps] √ᾱ_t of the base schedule, on the device
  torch::Tensor sqrt_one_minus;   // [diffusion_steps] √(1 − ᾱ_t)
  double guidance_max = 0.0;      // > 0: guidance-aware, γ ~ U[0, guidance_max] per window
};

// Grows a γ input into a student that has none (a copy of an unguided teacher or student): a new
// network with DenoiserConfig::guidance_max set, every existing weight copied, the γ path at zero, so
// it predicts exactly what it did. Throws ft::Error for a student that already has one.
void add_guidance_input(ModelBundle& student, double guidance_max);

// Loads the teacher onto `device` and checks that it matches the student (feature sizes, diffusion
// steps, normalisation stats — the data is normalised once, with the student's). Throws ft::Error
// naming the teacher file and the mismatch, or a bad steps / substeps value.
DistillationTeacher load_distillation_teacher(const std::string& path, int student_steps, int substeps,
                                              const ModelBundle& student, const torch::Device& device,
                                              double guidance_max = 0.0);

// One batch's distillation loss: each window noised to a random student step t, the teacher's target
// x̂0* computed without gradients (at the last step, t = 0, where the sampler returns x̂0 itself, the
// teacher's own x̂0), the masked MSE of the student's x̂0 against it. x0, audio: [B, N, ·]; text [B, text_dim]; mask [B, N, 1].
torch::Tensor distillation_loss(Denoiser& student, DistillationTeacher& teacher, const torch::Tensor& x0,
                                const torch::Tensor& text, const torch::Tensor& audio, const torch::Tensor& mask);

}  // namespace ft
