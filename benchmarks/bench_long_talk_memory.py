"""Peak memory of `freetalker generate` on long text talks: the CLI streams its npz and BVH through spool
files (tools/motion_spool.h), so its peak should stay flat as the talk grows; Python's ft.generate, which
returns the whole motion as arrays, is shown beside it for reference. The tiny model and 2 DDIM steps
keep the run short: the sampling cost is not what is measured.

    PYTHONPATH=build/python /usr/bin/python3 benchmarks/bench_long_talk_memory.py [MINUTES ...]   # default 5 20 60
"""
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
CLI = pathlib.Path(os.environ.get("FT_BUILD_DIR", ROOT / "build")) / "bin" / "freetalker"
TINY = ROOT / "assets" / "models" / "tiny-random.ftm"
PROMPTS = ["waves", "walks forward", "bows", "raises both hands"]


def talk(minutes: float) -> dict:
    segments, t = [], 0.0
    while t < minutes * 60:
        segments.append({"start": t, "end": t + 8.0, "text": PROMPTS[len(segments) % 4]})
        t += 8.0
    return {"fps": 30, "seed": 1, "segments": segments}


def peak_mb(command) -> tuple:
    """(wall seconds, peak resident MB) of one child process."""
    started = time.time()
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(process.pid, 0)
    if os.waitstatus_to_exitcode(status) != 0:
        sys.exit(f"failed: {' '.join(map(str, command))}\n{process.stderr.read().decode()[-2000:]}")
    return time.time() - started, usage.ru_maxrss / 1024


def main(minutes_list):
    print(f"{'minutes':>8} {'frames':>8} {'CLI s':>7} {'CLI peak MB':>12} {'outputs MB':>11} "
          f"{'ft.generate s':>14} {'ft.generate peak MB':>20}")
    with tempfile.TemporaryDirectory() as folder:
        folder = pathlib.Path(folder)
        for minutes in minutes_list:
            path = folder / f"talk{minutes}.json"
            path.write_text(json.dumps(talk(minutes)))
            outs = [folder / f"t{minutes}.npz", folder / f"t{minutes}.bvh", folder / f"t{minutes}.json"]
            seconds, cli_mb = peak_mb([CLI, "generate", path, *sum((["-o", o] for o in outs), []), "-m", TINY,
                                       "--steps", "2", "--method", "ddim", "--threads", "1", "-q"])
            size = sum(o.stat().st_size for o in outs) / 2**20
            script = (f"import freetalker as ft, json; m = ft.generate(json.load(open({str(path)!r})), model={str(TINY)!r},"
                      " steps=2, method='ddim', threads=1)")
            py_seconds, py_mb = peak_mb([sys.executable, "-c", script])
            for o in outs:
                o.unlink()
            print(f"{minutes:>8g} {int(minutes * 60 * 30):>8} {seconds:>7.1f} {cli_mb:>12.0f} {size:>11.0f} "
                  f"{py_seconds:>14.1f} {py_mb:>20.0f}", flush=True)


if __name__ == "__main__":
    main([float(m) for m in sys.argv[1:]] or [5, 20, 60])
