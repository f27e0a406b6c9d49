#!/usr/bin/env python3
"""Why a model flickers or stands still on speech it never saw (docs/MODEL.md, "Diagnosis: flicker and
stillness on unseen speech"). Every number of that section comes from one of these checks:

    PYTHONPATH=build/python /usr/bin/python3 tools/diagnose_speech_motion.py all [--model M.ftm] [--work DIR]
    ... diagnose_speech_motion.py table | verify | dims | audio | x0 | seams | stillness

  table      the issue's table: `freetalker generate` (50 steps, γ 0, audio-only timelines, 20 fps) on
             unseen BEAT speech, an unseen speaker's 11 s, the same 11 s through another recording
             chain (quieter + a noise floor), espeak-ng speech and the training clip's own speech;
             body/hand median joint speed, body jerk, frames with a joint faster than 5 m/s.
  verify     the torch mirror of the denoiser and sampler used below reproduces the C++ engine.
  dims       check 1: how much of the joints' speed comes from which feature dimensions (the 1e-3 std
             floors, finger rotations, arm rotations, root).
  audio      check 2: per-column z-scores of real speech against the model's training speech, what the
             audio token listens to, and which training population each frame resembles.
  x0         check 3: x̂0 magnitude per step, clamping, x̂0 of the training clip at each noise level,
             smoothing x̂0 at high noise only.
  seams      check 4: single clips vs DoubleTake (batch 8, 2, first take only), flicker at handshakes.
  stillness  check 5: the 11 s inputs: speech energy, does the audio change the motion, which
             population the frames resemble.

Needs /usr/bin/python3 with numpy and torch (Debian python3-torch; used for the mirror only), the
`freetalker` module (build/python), the CLI (build/bin/freetalker) and espeak-ng. Inputs: the BEAT
speech in ../shared/data/beat/wav (no motion; the default model never trained on it), the BEAT2
training clip in ../shared/data/beat2 and espeak-ng speech; generated files go to --work (default
/tmp/ft_diagnose). Single-threaded; `all` takes about 10 minutes on one core.
"""
import argparse
import glob
import json
import math
import os
import subprocess
import sys
import wave

import numpy as np

import freetalker as ft

REPO = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
CLI = os.path.join(REPO, "build", "bin", "freetalker")
DATA = os.path.normpath(os.path.join(REPO, "..", "shared", "data"))
FPS = ft.MODEL_FPS
BODY, HANDS = list(range(0, 22)), list(range(25, 55))   # SMPL-X joints: body 0–21, fingers 25–54
FAST = 5.0                                              # m/s: "a joint faster than this" is a flicker frame
STD_FLOOR = 1e-3                                        # the dataset writer's floor on per-dimension std
WINDOW = 120                                            # rows of one mirror clip (the default model's window)
# The recipe's window shares of its speech sources (docs/MODEL.md): espeak speech 0.30, BEAT2 0.20.
SPEECH_SHARES = {"espeak": 0.30, "beat2": 0.20}
SPEECH_COLUMNS = np.r_[0:108, 1132]                     # every audio column but the (zero) WavLM slots
AUDIO_GROUPS = [("MFCC", 0, 40), ("log-mel", 40, 104), ("energy", 104, 105), ("Δenergy", 105, 106),
                ("pitch", 106, 107), ("Δpitch", 107, 108), ("onset", 1132, 1133)]


# ----------------------------------------------------------------------------------------------- inputs

def beat_wav(name):
    return os.path.join(DATA, "beat", "wav", name + ".wav")


TRAIN_CLIP = os.path.join(DATA, "beat2", "2_scott_0_1_1")


def write_wav(path, samples, rate=16000):
    pcm = (np.clip(samples, -1, 1) * 32767).astype("<i2")
    with wave.open(path, "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(rate)
        w.writeframes(pcm.tobytes())


def make_inputs(work):
    """The speech files of the checks, as (name, wav, seconds) — made once in `work`."""
    os.makedirs(work, exist_ok=True)
    lawrence, _ = ft.decode_audio(beat_wav("4_lawrence_0_19_19"))
    eleven = lawrence[30 * 16000:41 * 16000]  # 11 s of an unseen speaker, from 30 s on
    files = {"lawrence11": eleven,
             # the same words through another recording chain: 10 dB quieter over a −50 dBFS noise floor
             "lawrence11_noisy": eleven * 0.3 + np.random.default_rng(0).normal(0, 0.003, len(eleven))}
    for name, samples in files.items():
        path = os.path.join(work, name + ".wav")
        if not os.path.exists(path):
            write_wav(path, samples)
    espeak = os.path.join(work, "espeak30.wav")
    if not os.path.exists(espeak):
        with open(os.path.join(DATA, "beat", "beat_transcripts_words.txt"), encoding="utf-8") as f:
            text = " ".join(f.read().split()[:220])
        subprocess.run(["espeak-ng", "-v", "en-us", "-s", "160", "-p", "50", "-w", espeak, text], check=True)
    return [("scott30 (unseen BEAT)", beat_wav("2_scott_0_14_14"), 30),
            ("lawrence30 (unseen BEAT)", beat_wav("4_lawrence_0_19_19"), 30),
            ("lawrence11 (unseen speaker)", os.path.join(work, "lawrence11.wav"), 11),
            ("lawrence11_noisy (other chain)", os.path.join(work, "lawrence11_noisy.wav"), 11),
            ("espeak30 (corpus-like)", espeak, 30),
            ("BEAT2 training speech", TRAIN_CLIP + ".wav", 30)]


def training_speech(work):
    """The model's training speech rows: an espeak corpus from the recipe's generator + the BEAT2 clip."""
    corpus = os.path.join(work, "synth_speech")
    if not os.path.isdir(corpus):
        subprocess.run([CLI, "synth", "--out", corpus, "--clips", "200", "--speech-fraction", "1", "--seed", "1",
                        "-j", "1", "-q"], check=True, stdout=subprocess.DEVNULL)
    espeak = np.concatenate([np.load(f) for f in sorted(glob.glob(corpus + "/audio/*.npy"))]).astype(np.float64)
    beat2 = ft.audio_features(TRAIN_CLIP + ".wav").astype(np.float64)
    motion = np.concatenate([np.load(f) for f in sorted(glob.glob(corpus + "/motion/*.npy"))]).astype(np.float64)
    return espeak, beat2, motion


def training_beat2_motion():
    clip = ft.resample(ft.read_smplx_npz(TRAIN_CLIP + ".npz").clip, FPS)
    features, _ = ft.encode(clip)
    return clip, features


# ---------------------------------------------------------------------------------------------- metrics

def motion_metrics(joints, fps=FPS):
    """The issue's columns for joints (T, 55, 3): median joint speeds, mean body jerk, flicker frames."""
    speed = np.linalg.norm(np.diff(joints, axis=0), axis=2) * fps
    jerk = np.linalg.norm(np.diff(joints, n=3, axis=0), axis=2) * fps ** 3
    return {"body": float(np.median(speed[:, BODY])), "hand": float(np.median(speed[:, HANDS])),
            "jerk": float(np.mean(jerk[:, BODY])), "fast": float(np.mean((speed > FAST).any(axis=1)))}


def metrics_text(m):
    return f"body {m['body']:.3f} m/s  hand {m['hand']:.3f} m/s  jerk {m['jerk']:5.0f} m/s³  fast {100 * m['fast']:4.1f} %"


def mean_metrics(items):
    return {k: float(np.mean([m[k] for m in items])) for k in items[0]}


def angular_speed(quats, fps=FPS):
    """Per frame step and joint: the local rotation's angular speed in °/s, from (T, 55, 4) wxyz."""
    dot = np.abs(np.sum(quats[1:] * quats[:-1], axis=2)).clip(0, 1)
    return np.degrees(2 * np.arccos(dot)) * fps


def rotation_dims(joints):
    return [ft.feature_layout.ROTATIONS + 6 * (j - 1) + c for j in joints for c in range(6)]


# ------------------------------------------------------------------------------------- the torch mirror
# The denoiser and the respaced DDPM chain of native/src/engine/{denoiser,schedule,sampler}.cc, in
# Python torch, so the checks can read and edit x̂0 at every step; `verify` shows it equals the engine.

M64 = (1 << 64) - 1


def mix_seed(seed, stream):  # base/seeds.cc: a clip's noise stream
    z = (seed + 0x9E3779B97F4A7C15 * (stream + 1)) & M64
    z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & M64
    z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & M64
    return z ^ (z >> 31)


class Mirror:
    """The denoiser's forward pass from a .ftm's weights (also used by tools/diagnose_text_use.py and
    tools/diagnose_detail.py). Every check here noises and samples on the plain cosine
    (respaced_schedule), so by default a model with another noise_shift is refused; schedule_free=True
    is for a caller that brings its own schedule."""

    def __init__(self, path, schedule_free=False):
        import torch
        self.torch = torch
        torch.set_num_threads(1)
        archive = np.load(path)
        self.config = json.loads(str(archive["manifest"]))["config"]
        if not schedule_free and self.config.get("noise_shift", 1.0) != 1.0:
            raise SystemExit(f"{path}: noise_shift {self.config['noise_shift']}: this mirror samples the plain cosine only")
        self.mean = archive["stats/mean"].astype(np.float64)
        self.std = archive["stats/std"].astype(np.float64)
        self.w = {k[len("weights/"):]: torch.from_numpy(archive[k].copy()) for k in archive.files
                  if k.startswith("weights/")}
        c = self.config
        # The model's own ᾱ_t (its noise_shift applied, as DenoiserConfig::noise_schedule does).
        self.alpha_bars = cosine_alpha_bars(c["diffusion_steps"], shift=c.get("noise_shift", 1.0))
        self.layers = []
        for layer in range(c["layers"]):
            prefix = f"encoder.layers.{layer}."
            encoder = torch.nn.TransformerEncoderLayer(c["latent_dim"], c["heads"], c["ff_dim"], 0.0,
                                                       activation="gelu", batch_first=True)
            encoder.load_state_dict({k[len(prefix):]: v for k, v in self.w.items() if k.startswith(prefix)})
            encoder.eval()
            self.layers.append(encoder)

    def linear(self, name, x):
        return self.torch.nn.functional.linear(x, self.w[name + ".weight"], self.w[name + ".bias"])

    def forward(self, x, t, audio, text=None):
        """x̂0 for x_t [1, N, 659] at network timestep t with audio [1, N, 1133] and a text embedding
        [1, text_dim] (None: ∅)."""
        torch = self.torch
        with torch.no_grad():
            table = self.w["positions"]
            time = self.linear("time_mlp.2", torch.nn.functional.silu(self.linear("time_mlp.0", table[t])))
            if text is None:
                text = torch.zeros(1, self.config["text_dim"])
            gain = self.config.get("text_gain", 1.0)  # DenoiserConfig::text_gain
            first = self.linear("token_in", torch.cat([self.linear("text_in", text * gain), time], -1)).unsqueeze(1)
            frames = self.linear("token_in", torch.cat([self.linear("audio_in", audio), self.linear("motion_in", x)], -1))
            if "text_frames_in.weight" in self.w:   # DenoiserConfig::text_frames: text scaled to unit rms
                frames = frames + self.linear("text_frames_in", text * math.sqrt(text.shape[-1])).unsqueeze(1)
            h = torch.cat([first, frames], 1) + table[: x.shape[1] + 1].unsqueeze(0)
            for layer in self.layers:
                h = layer(h)
            head = self.linear("motion_out", h[:, 1:])
            if "skip.weight" in self.w:  # DenoiserConfig::output_skip: ᾱ_t × gain × a linear map of x_t
                head = head + (float(self.alpha_bars[t]) * self.config["output_skip"]) * self.linear("skip", x)
            return head

    def sample(self, audio, seed, steps=50, edit=None):
        """One clip (∅ text, γ 0) → normalised motion [N, 659]; edit(k, t, x̂0, x_t) may return a new x̂0."""
        torch = self.torch
        schedule = respaced_schedule(steps)
        generator = torch.Generator().manual_seed(seed)
        a = torch.as_tensor(np.asarray(audio, np.float32)).unsqueeze(0)
        shape = (a.shape[1], self.config["motion_dim"])
        x = torch.randn(shape, generator=generator).unsqueeze(0)
        for k in range(len(schedule["map"]) - 1, -1, -1):
            t = schedule["map"][k]
            x0 = self.forward(x, torch.tensor([t]), a)
            if edit is not None:
                edited = edit(k, t, x0, x)
                x0 = x0 if edited is None else edited
            if k == 0:
                return x0[0].double().numpy()
            noise = torch.randn(shape, generator=generator).unsqueeze(0)
            x = x0 * schedule["c1"][k] + x * schedule["c2"][k] + noise * math.exp(0.5 * schedule["log_var"][k])

    def joints(self, normalised):
        return ft.fk(ft.decode(normalised * self.std + self.mean).clip)


def cosine_alpha_bars(steps=1000, max_beta=0.999, shift=1.0):
    """NoiseSchedule::cosine(steps, max_beta, shift) (schedule.cc): the plain cosine's ᾱ, then, for a
    shift ≠ 1, its SNR divided by shift² at every step."""
    def alpha_bar(s):
        return math.cos((s + 0.008) / 1.008 * math.pi / 2) ** 2
    betas = [min(1 - alpha_bar((i + 1) / steps) / alpha_bar(i / steps), max_beta) for i in range(steps)]
    plain = np.cumprod(1 - np.array(betas))
    return plain if shift == 1.0 else plain / (plain + shift * shift * (1.0 - plain))


def respaced_schedule(count, base=1000, alpha_bars=None):
    """evenly_spaced_timesteps + NoiseSchedule::respaced (schedule.cc), DDPM posterior coefficients, of
    the plain cosine or of the given ᾱ over `base` steps (e.g. a shifted schedule's)."""
    if count == 1:
        kept = [base - 1]
    else:
        stride, kept, position = (base - 1) / (count - 1), [], 0.0
        for _ in range(count):
            step = int(round(position))
            if not kept or step > kept[-1]:
                kept.append(step)
            position += stride
    ab = (cosine_alpha_bars(base) if alpha_bars is None else np.asarray(alpha_bars))[kept]
    ab_prev = np.append(1.0, ab[:-1])
    betas = 1 - ab / ab_prev
    variance = betas * (1 - ab_prev) / (1 - ab)
    log_var = np.log(np.append(variance[1] if len(kept) > 1 else betas[0], variance[1:]))
    return {"map": kept, "c1": betas * np.sqrt(ab_prev) / (1 - ab),
            "c2": (1 - ab_prev) * np.sqrt(1 - betas) / (1 - ab), "log_var": log_var}


def clips_text(mirror, clips):
    """The mean metrics of mirror clips (start, seed, normalised motion), as text."""
    return metrics_text(mean_metrics([motion_metrics(mirror.joints(x)) for _, _, x in clips]))


def mirror_clips(mirror, wav, starts, seeds, **options):
    """(start, seed, normalised motion) of 6-s clips of `wav` sampled by the mirror."""
    audio = ft.audio_features(wav)
    return [(s, seed, mirror.sample(audio[s:s + WINDOW], mix_seed(seed, s), **options)) for s in starts for seed in seeds]


# ----------------------------------------------------------------------------------------------- checks

def generate(timeline, out_npz, report=None, extra=()):
    outs = [out_npz] + ([report] if report else [])
    subprocess.run([CLI, "generate", timeline, "-o", *outs, "--threads", "1", "-q", *extra], check=True,
                   stdout=subprocess.DEVNULL)
    return np.load(out_npz)["joints"]


def audio_timeline(work, name, wav, seconds, seed=0):
    path = os.path.join(work, name + ".json")
    with open(path, "w") as f:
        json.dump({"fps": FPS, "seed": seed,
                   "segments": [{"start": 0, "end": seconds, "audio": os.path.abspath(wav), "gamma": 0.0}]}, f)
    return path


def check_table(args):
    print("## table: freetalker generate, 50 steps, γ 0, audio-only, 20 fps (mean of seeds 0 and 1)")
    clip, _ = training_beat2_motion()
    print(f"  {'real BEAT2 motion (2_scott_0_1_1)':32s} {metrics_text(motion_metrics(ft.fk(clip)))}")
    for label, wav, seconds in make_inputs(args.work):
        name = label.split()[0]
        runs = []
        for seed in (0, 1):
            timeline = audio_timeline(args.work, f"{name}_s{seed}", wav, seconds, seed)
            runs.append(motion_metrics(generate(timeline, os.path.join(args.work, f"{name}_s{seed}.npz"),
                                                extra=("--model", args.model))))
        print(f"  {label:32s} {metrics_text(mean_metrics(runs))}")


def check_verify(args):
    print("## verify: torch mirror vs the C++ engine (one 6-s clip, seed 5; speech from 0 s and from 12 s)")
    mirror = Mirror(args.model)
    wav = beat_wav("2_scott_0_14_14")
    audio = ft.audio_features(wav)
    for offset in (0.0, 12.0):
        timeline = audio_timeline(args.work, "verify", wav, WINDOW / FPS, seed=5)
        with open(timeline) as f:
            spec = json.load(f)
        spec["segments"][0]["audio_offset"] = offset
        with open(timeline, "w") as f:
            json.dump(spec, f)
        engine = generate(timeline, os.path.join(args.work, "verify.npz"), extra=("--model", args.model))
        first = int(round(offset * FPS))
        ours = mirror.joints(mirror.sample(audio[first:first + WINDOW], mix_seed(5, 0)))
        print(f"  audio_offset {offset:4.1f} s: max joint difference {np.abs(ours - engine).max():.2e} m over "
              f"{len(engine)} frames")


def check_dims(args):
    print("## check 1: which feature dimensions carry the joints' speed (6-s clips, each group set to the"
          " training mean)")
    mirror = Mirror(args.model)
    floored = list(np.where(mirror.std <= STD_FLOOR * 1.0001)[0])
    groups = {"the %d floored dims" % len(floored): floored,
              "finger rotations (joints 25–54)": rotation_dims(range(25, 55)),
              "body rotations (joints 1–21)": rotation_dims(range(1, 22)),
              "arm rotations (collars to wrists)": rotation_dims([13, 14, 16, 17, 18, 19, 20, 21]),
              "root (yaw, velocity, height)": list(range(4)),
              "pelvis-fit ric (joints 1–3)": list(range(4, 13))}
    names = ["pelvis", "l_hip", "r_hip", "spine1", "l_knee", "r_knee", "spine2", "l_ankle", "r_ankle", "spine3",
             "l_foot", "r_foot", "neck", "l_collar", "r_collar", "head", "l_shoulder", "r_shoulder", "l_elbow",
             "r_elbow", "l_wrist", "r_wrist", "jaw", "l_eye", "r_eye"]
    which = sorted({names[(d - ft.feature_layout.ROTATIONS) // 6 + 1] for d in floored
                    if d >= ft.feature_layout.ROTATIONS and d < ft.feature_layout.VELOCITIES and
                    (d - ft.feature_layout.ROTATIONS) // 6 + 1 < len(names)})
    print(f"  floored dims: {floored} (rotation channels of {', '.join(which)})")
    clips = mirror_clips(mirror, beat_wav("2_scott_0_14_14"), [0, 240, 480], [0, 1])
    base = mean_metrics([motion_metrics(mirror.joints(x)) for _, _, x in clips])
    print(f"  {'as generated':34s} {metrics_text(base)}")
    for label, dims in groups.items():
        edited = []
        for _, _, x in clips:
            y = x.copy()
            y[:, dims] = 0.0  # normalised 0 = the training mean
            edited.append(motion_metrics(mirror.joints(y)))
        m = mean_metrics(edited)
        print(f"  {label:34s} {metrics_text(m)}  (hand speed {100 * (m['hand'] / base['hand'] - 1):+.0f} %)")
    clip, features = training_beat2_motion()
    arms = {16: "shoulders", 18: "elbows", 20: "wrists"}
    real = angular_speed(np.asarray(clip.rotations))
    made = np.concatenate([angular_speed(np.asarray(ft.decode(x * mirror.std + mirror.mean).clip.rotations))
                           for _, _, x in clips])
    print("  local rotation speed p95 (°/s), generated vs real BEAT2: " + ", ".join(
        f"{name} {np.percentile(made[:, [j, j + 1]], 95):.0f} vs {np.percentile(real[:, [j, j + 1]], 95):.0f}"
        for j, name in arms.items()))
    # What a flicker looks like: the right elbow's rotation angle frame by frame, generated and real.
    def elbow_angles(quats):
        return np.degrees(2 * np.arccos(np.abs(quats[:, 19, 0]).clip(0, 1))).round().astype(int)
    generated = elbow_angles(np.asarray(ft.decode(clips[1][2] * mirror.std + mirror.mean).clip.rotations))
    real_elbow = elbow_angles(np.asarray(clip.rotations))
    print(f"  right elbow angle (°), frames 30–59 of a generated clip: {' '.join(map(str, generated[30:60]))}")
    print(f"  right elbow angle (°), frames 30–59 of the real BEAT2 clip: {' '.join(map(str, real_elbow[30:60]))}")
    z = np.abs((features - mirror.mean) / mirror.std)
    for label, dims in groups.items():
        print(f"  BEAT2 training motion, {label:34s} |z| median {np.median(z[:, dims]):.1f}  max {z[:, dims].max():.0f}")


def speech_statistics(espeak, beat2):
    """Per-column mean and std of the training speech, the two sources weighted by their window shares."""
    w = np.r_[np.full(len(espeak), SPEECH_SHARES["espeak"] / len(espeak)),
              np.full(len(beat2), SPEECH_SHARES["beat2"] / len(beat2))]
    rows = np.r_[espeak, beat2]
    mean = (w[:, None] * rows).sum(0) / w.sum()
    std = np.sqrt((w[:, None] * (rows - mean) ** 2).sum(0) / w.sum())
    return mean, std


def beat2_neighbour_share(features, espeak, beat2, k=5):
    """Per frame: the share of BEAT2 rows among its k nearest training speech rows (standardised)."""
    import torch
    rows = np.r_[espeak, beat2][:, SPEECH_COLUMNS]
    mean, std = rows.mean(0), rows.std(0) + 1e-9
    source = np.r_[np.zeros(len(espeak)), np.ones(len(beat2))]
    train = torch.tensor((rows - mean) / std)
    query = torch.tensor((features[:, SPEECH_COLUMNS] - mean) / std)
    nearest = torch.cdist(query, train).topk(k, largest=False).indices.numpy()
    return source[nearest].mean(1)


def check_audio(args):
    print("## check 2: real speech against the training speech (per-column z-scores)")
    espeak, beat2, _ = training_speech(args.work)
    mean, std = speech_statistics(espeak, beat2)
    cols = SPEECH_COLUMNS
    print(f"  training speech: {len(espeak)} espeak rows + {len(beat2)} BEAT2 rows; column std from "
          f"{std[cols].min():.4f} (col {cols[std[cols].argmin()]}) to {std[cols].max():.0f} (col {cols[std[cols].argmax()]})")
    print("  audio normalisation: none (the trainer and generate feed raw features; the model file stores no audio stats)")
    mirror = Mirror(args.model)
    weight = mirror.w["audio_in.weight"].double().numpy()
    for label, wav, seconds in make_inputs(args.work):
        x = ft.audio_features(wav).astype(np.float64)[: int(seconds * FPS)]
        z = (x[:, cols] - mean[cols]) / np.maximum(std[cols], 1e-9)
        far = (np.abs(z) > 5).mean(0)
        worst = ", ".join(f"col {cols[i]} {100 * far[i]:.0f} %" for i in np.argsort(-far)[:3])
        share = beat2_neighbour_share(x, espeak, beat2)
        print(f"  {label:32s} frames with a column beyond 5σ {100 * (np.abs(z) > 5).any(1).mean():4.1f} % "
              f"(worst {worst}); median |z| {np.median(np.abs(z)):.2f}; frames nearest to BEAT2 rows "
              f"{100 * (share > 0.5).mean():3.0f} %")
    x = ft.audio_features(beat_wav("2_scott_0_14_14")).astype(np.float64)
    total = np.linalg.norm((x - mean) @ weight.T, axis=1).mean()
    parts = ", ".join(f"{g} {100 * np.linalg.norm((x[:, a:b] - mean[a:b]) @ weight[:, a:b].T, axis=1).mean() / total:.0f} %"
                      for g, a, b in AUDIO_GROUPS)
    print(f"  what the audio token hears (|audio_in · (x − mean)| per group / all, unseen BEAT speech): {parts}")


def smooth_in_time(x0, sigma=2.0):
    """A Gaussian low-pass of x̂0 [1, N, D] along time (edges replicated)."""
    import torch
    radius = int(3 * sigma)
    kernel = np.exp(-0.5 * (np.arange(-radius, radius + 1) / sigma) ** 2)
    kernel = torch.tensor(kernel / kernel.sum(), dtype=x0.dtype).view(1, 1, -1)
    rows = torch.nn.functional.pad(x0[0].T.unsqueeze(1), (radius, radius), mode="replicate")
    return torch.nn.functional.conv1d(rows, kernel)[:, 0].T.unsqueeze(0)


def check_x0(args):
    print("## check 3: x̂0 during sampling (no clamp in sampler.cc / guidance.cc)")
    import torch
    mirror = Mirror(args.model)
    espeak, beat2_audio, synth_motion = training_speech(args.work)
    _, beat2_motion = training_beat2_motion()
    train = (np.r_[synth_motion, beat2_motion] - mirror.mean) / mirror.std
    lo, hi = torch.tensor(train.min(0)).float(), torch.tensor(train.max(0)).float()
    audio = ft.audio_features(beat_wav("2_scott_0_14_14"))[120:240]
    trace = []

    def record(k, t, x0, x):
        v = x0[0]
        trace.append((t, float(v.abs().max()), float(v.pow(2).mean().sqrt()), float(((v < lo) | (v > hi)).float().mean())))
    mirror.sample(audio, mix_seed(0, 120), edit=record)
    shown = trace[::7] if (len(trace) - 1) % 7 == 0 else trace[::7] + trace[-1:]
    for t, peak, rms, outside in shown:
        print(f"  t {t:3d}: max |x̂0| {peak:5.1f}  rms {rms:4.2f}  outside the training range {100 * outside:.1f} %")
    print(f"  training data rms: synthetic {np.sqrt((train[:len(synth_motion)] ** 2).mean()):.2f}, "
          f"BEAT2 {np.sqrt((train[len(synth_motion):] ** 2).mean()):.2f}; max |z| {np.abs(train).max():.0f}")
    variants = {"as sampled": None,
                "x̂0 clamped to the training range": lambda k, t, x0, x: torch.max(torch.min(x0, hi), lo),
                "x̂0 smoothed in time at t ≥ 900": lambda k, t, x0, x: smooth_in_time(x0) if t >= 900 else None,
                "x̂0 smoothed in time at t ≥ 700": lambda k, t, x0, x: smooth_in_time(x0) if t >= 700 else None}
    for label, edit in variants.items():
        clips = mirror_clips(mirror, beat_wav("2_scott_0_14_14"), [0, 240, 480], [0, 1], edit=edit)
        print(f"  {label:34s} {clips_text(mirror, clips)}")
    if args.full_chain:
        clips = mirror_clips(mirror, beat_wav("2_scott_0_14_14"), [0, 240, 480], [0], steps=1000)
        print(f"  {'1000 steps instead of 50':34s} {clips_text(mirror, clips)}")
    print("  x̂0 of the BEAT2 training clip from x_t = √ᾱ·x0 + √(1−ᾱ)·ε (3 windows), against its own jerk"
          f" {motion_metrics(mirror.joints((beat2_motion[:WINDOW] - mirror.mean) / mirror.std))['jerk']:.0f} m/s³:")
    alpha_bar = cosine_alpha_bars()
    z = (beat2_motion - mirror.mean) / mirror.std
    generator = torch.Generator().manual_seed(3)
    for t in [10, 300, 700, 900, 999]:
        rows = []
        for s in [0, 400, 800]:
            x0 = torch.tensor(z[s:s + WINDOW]).float().unsqueeze(0)
            xt = math.sqrt(alpha_bar[t]) * x0 + math.sqrt(1 - alpha_bar[t]) * torch.randn(x0.shape, generator=generator)
            a = torch.tensor(beat2_audio[s:s + WINDOW]).float().unsqueeze(0)
            pred = mirror.forward(xt, torch.tensor([t]), a)[0].double().numpy()
            rows.append((np.sqrt(((pred - z[s:s + WINDOW]) ** 2).mean()), motion_metrics(mirror.joints(pred))))
        m = mean_metrics([r[1] for r in rows])
        print(f"    t {t:3d}: rms error {np.mean([r[0] for r in rows]):.2f} (normalised)  x̂0: {metrics_text(m)}")


def check_seams(args):
    print("## check 4: DoubleTake windows and per-clip seeds (30 s of unseen BEAT speech, seed 0)")
    wav = beat_wav("2_scott_0_14_14")
    timeline = audio_timeline(args.work, "seams", wav, 30)
    report = os.path.join(args.work, "seams_report.json")
    runs = {"DoubleTake, batch 8 (one window)": ("--batch", "8"), "DoubleTake, batch 2 (3 windows)": ("--batch", "2"),
            "first take only": ("--first-take-only",)}
    for label, extra in runs.items():
        joints = generate(timeline, os.path.join(args.work, "seams.npz"), report, ("--model", args.model, *extra))
        starts = [c["start_frame"] for c in json.load(open(report))["clips"]]
        fast = (np.linalg.norm(np.diff(joints, axis=0), axis=2) * FPS > FAST).any(1)
        near = np.zeros(len(fast), bool)
        for s in starts[1:]:
            for edge in (s, s + 20):  # the handshake's first and last frame (h = 20)
                near[max(0, edge - 3):edge + 3] = True
        print(f"  {label:32s} {metrics_text(motion_metrics(joints))}; flicker frames within 3 of a handshake edge "
              f"{100 * fast[near].mean():.0f} %, elsewhere {100 * fast[~near].mean():.0f} %")
    mirror = Mirror(args.model)
    clips = mirror_clips(mirror, wav, [0, 240, 480], [0, 1, 2])
    per_seed = [motion_metrics(mirror.joints(x)) for _, _, x in clips]
    print(f"  {'single 6-s clips (9: 3 starts × 3 seeds)':32s} {metrics_text(mean_metrics(per_seed))}; fast frames per "
          f"clip from {100 * min(m['fast'] for m in per_seed):.0f} to {100 * max(m['fast'] for m in per_seed):.0f} %")
    # Where in a clip the small jumps of otherwise smooth (espeak-driven) motion fall: by window row.
    espeak = [w for label, w, _ in make_inputs(args.work) if label.startswith("espeak")][0]
    jumps = np.zeros(WINDOW - 1)
    clips = mirror_clips(mirror, espeak, range(0, 1200, 100), [0, 1])
    for _, _, x in clips:
        jumps += (np.linalg.norm(np.diff(mirror.joints(x), axis=0), axis=2) * FPS).max(1) > 1.0
    jumps /= len(clips)
    other = np.r_[jumps[7:20], jumps[30:]].mean()
    print(f"  independent espeak clips ({len(clips)}), share with a joint > 1 m/s: rows 0–7 {100 * jumps[:7].mean():.0f} %, "
          f"rows 20–30 (just after a handshake) {100 * jumps[20:30].mean():.0f} %, other rows {100 * other:.0f} %")


def check_stillness(args):
    print("## check 5: the still result (11 s inputs and espeak speech)")
    espeak, beat2, _ = training_speech(args.work)
    mirror = Mirror(args.model)
    clips = sorted(glob.glob(os.path.join(args.work, "synth_speech", "motion", "*.npy")))
    truth = [motion_metrics(ft.fk(ft.decode(np.load(f).astype(np.float64)).clip)) for f in clips[::5]]
    median = {k: float(np.median([m[k] for m in truth])) for k in truth[0]}
    print(f"  {'espeak corpus ground truth':32s} {metrics_text(median)} (median of {len(truth)} clips)")
    starts_seeds = [(s, seed) for s in (0, 100) for seed in (0, 1)]
    for label, wav, seconds in make_inputs(args.work):
        audio = ft.audio_features(wav)[: int(seconds * FPS)]
        energy = audio[:, ft.AUDIO_FEATURE_LAYOUT["energy"]]
        heard = [mirror.sample(audio[s:s + WINDOW], mix_seed(seed, s)) for s, seed in starts_seeds]
        silent = [mirror.sample(np.zeros_like(audio[s:s + WINDOW]), mix_seed(seed, s)) for s, seed in starts_seeds]
        change = np.mean([np.sqrt(((a - b) ** 2).mean()) for a, b in zip(heard, silent)])
        share = beat2_neighbour_share(audio.astype(np.float64), espeak, beat2)
        print(f"  {label:32s} speech energy > 0 in {100 * (energy > 0).mean():3.0f} % of frames; output with vs "
              f"without audio differs by rms {change:.2f} (normalised); frames nearest to BEAT2 speech "
              f"{100 * (share > 0.5).mean():3.0f} %; {clips_text(mirror, [(0, 0, x) for x in heard])}")
    none = [mirror.sample(np.zeros((WINDOW, mirror.config["audio_dim"])), mix_seed(seed, 0)) for seed in (0, 1)]
    print(f"  {'no audio (zeros)':32s} {clips_text(mirror, [(0, 0, x) for x in none])}")


CHECKS = {"table": check_table, "verify": check_verify, "dims": check_dims, "audio": check_audio, "x0": check_x0,
          "seams": check_seams, "stillness": check_stillness}


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("check", choices=list(CHECKS) + ["all"])
    p.add_argument("--model", default=ft.default_model_path(), help=".ftm file (default: the bundled model)")
    p.add_argument("--work", default="/tmp/ft_diagnose", help="folder for generated speech, timelines and motion")
    p.add_argument("--full-chain", action="store_true", help="x0: also sample with 1000 steps (slow)")
    args = p.parse_args()
    os.makedirs(args.work, exist_ok=True)
    for name in (CHECKS if args.check == "all" else [args.check]):
        CHECKS[name](args)
        sys.stdout.flush()


if __name__ == "__main__":
    main()
