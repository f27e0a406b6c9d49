"""Sampler speed: FreeTalker's C++ loop next to the same loop in Python with python3-torch.

    PYTHONPATH=build/python /usr/bin/python3 benchmarks/bench_sampler.py [--steps 10] [--batches 2,8,16]

Runs `freetalker bench sampler --json` (paper-size denoiser, guided sampling with both branches in ONE
batched forward per step, plus a plain GEMM of the same matrix shapes as the machine's practical
limit), then times, in this same process run, what the official code does: a Python loop over steps
with TWO separate forwards per step for guidance (torch.nn.TransformerEncoder of the same size,
random weights), followed by the same posterior update. Both use the same number of threads and
OpenBLAS single-threaded.
"""
import argparse
import json
import math
import os
import pathlib
import subprocess
import time

# Same BLAS threading as the C++ side (ft::configure_threads): OpenBLAS single-threaded under torch's
# own threads. Without it both sides spin-wait on each other and the comparison measures that instead.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
import torch  # noqa: E402

ROOT = pathlib.Path(__file__).resolve().parents[1]


class PythonDenoiser(torch.nn.Module):
    """The MDM-style denoiser as the official Python code builds it (DESIGN notes §4)."""

    def __init__(self, d=256, layers=8, heads=4, ff=1024, motion=659, audio=1133, text=512, max_len=1000):
        super().__init__()
        self.motion_in = torch.nn.Linear(motion, d)
        self.audio_in = torch.nn.Linear(audio, d)
        self.text_in = torch.nn.Linear(text, d)
        self.token_in = torch.nn.Linear(2 * d, d)
        self.time_mlp = torch.nn.Sequential(torch.nn.Linear(d, d), torch.nn.SiLU(), torch.nn.Linear(d, d))
        layer = torch.nn.TransformerEncoderLayer(d, heads, ff, 0.1, activation="gelu")
        self.encoder = torch.nn.TransformerEncoder(layer, layers)
        self.motion_out = torch.nn.Linear(d, motion)
        pos = torch.arange(max_len).float()[:, None]
        div = torch.exp(torch.arange(0, d, 2).float() * (-math.log(10000.0) / d))
        pe = torch.zeros(max_len, d)
        pe[:, 0::2], pe[:, 1::2] = torch.sin(pos * div), torch.cos(pos * div)
        self.register_buffer("pe", pe)

    def forward(self, x, t, text, audio):  # x [B, N, 659], t [B], text [B, 512], audio [B, N, 1133]
        first = self.token_in(torch.cat([self.text_in(text), self.time_mlp(self.pe[t])], -1))[:, None]
        frames = self.token_in(torch.cat([self.audio_in(audio), self.motion_in(x)], -1))
        h = torch.cat([first, frames], 1) + self.pe[: x.shape[1] + 1]
        h = self.encoder(h.transpose(0, 1)).transpose(0, 1)
        return self.motion_out(h[:, 1:])


def python_loop_ms_per_step(net, batch, frames, steps, gamma=0.5):
    alphas = [math.cos(((s / 1000 + 0.008) / 1.008) * math.pi / 2) ** 2 for s in range(1001)]
    x = torch.randn(batch, frames, 659)
    text, audio = torch.randn(batch, 512), torch.randn(batch, frames, 1133)
    null_text = torch.zeros_like(text)
    with torch.no_grad():
        start = time.perf_counter()
        for k in reversed(range(steps)):
            t = torch.full((batch,), k, dtype=torch.long)
            cond = net(x, t, text, audio)           # two separate forwards, as the official loop does
            uncond = net(x, t, null_text, audio)
            x0 = gamma * cond + (1 - gamma) * uncond
            a_t, a_prev = alphas[k + 1] / alphas[0], alphas[k] / alphas[0]
            beta = min(1 - a_t / a_prev, 0.999)
            c1 = beta * math.sqrt(a_prev) / (1 - a_t)
            c2 = (1 - a_prev) * math.sqrt(1 - beta) / (1 - a_t)
            x = c1 * x0 + c2 * x + (math.sqrt(beta * (1 - a_prev) / (1 - a_t)) * torch.randn_like(x) if k else 0)
        return (time.perf_counter() - start) * 1e3 / steps


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--batches", default="2,8,16")
    ap.add_argument("--frames", type=int, default=180)
    ap.add_argument("--threads", type=int, default=os.cpu_count())
    ap.add_argument("--cli", default=str(ROOT / os.environ.get("FT_BUILD_DIR", "build") / "bin" / "freetalker"))
    args = ap.parse_args()

    native = json.loads(subprocess.run(
        [args.cli, "bench", "sampler", "--json", "--batches", args.batches, "--steps", str(args.steps),
         "--frames", str(args.frames), "--threads", str(args.threads)],
        check=True, capture_output=True, text=True).stdout)

    torch.set_num_threads(args.threads)
    torch.manual_seed(0)
    net = PythonDenoiser().eval()
    print(f"paper-size denoiser ({native['parameters']:,} parameters), {args.frames} frames, {args.steps} steps, "
          f"{args.threads} threads, guided (text + ∅ branch per item)")
    print(f"{'batch':>5} {'C++ ms/step':>12} {'GFLOP/s':>8} {'GEMM GFLOP/s':>13} {'Python ms/step':>15} {'C++ speed-up':>13}")
    for row in native["batches"]:
        b = row["batch"]
        py_ms = python_loop_ms_per_step(net, b, args.frames, args.steps)
        print(f"{b:>5} {row['ms_per_step']:>12.1f} {row['gflops']:>8.1f} {row['gemm_gflops']:>13.1f} "
              f"{py_ms:>15.1f} {py_ms / row['ms_per_step']:>12.2f}x")


if __name__ == "__main__":
    main()
