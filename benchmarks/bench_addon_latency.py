"""Time to the first visible result in Blender: Generate pressed on the add-on's demo talk
(assets/examples/addon_demo.json, 12 s, its speech made with espeak-ng) until the keys are on the rig,
split into the native generation and the writing of the keys, for several presses in one session (the
first press also loads the model and the text encoder; later ones reuse the loaded model from the
engine's pool, engine/model_pool.h), then the same number of presses with the pool emptied before
each, for the difference in the same run.

    blender -b --factory-startup -P benchmarks/bench_addon_latency.py -- [--presses 3] [--preset DRAFT]
    blender -b --factory-startup -P benchmarks/bench_addon_latency.py -- --steps 50 --method ddpm
    build/blender-venvs/bpy-5.0.1/bin/python benchmarks/bench_addon_latency.py -- --steps 10 --method ddim

--preset runs a Steps preset as the Generate button does (Draft: with the bundled default, the 10 DDIM
steps at η 0.8 its card names); --steps/--method run the default model at that setting instead.

Prints figures; asserts nothing.
"""
import argparse
import os
import shutil
import subprocess
import sys
import tempfile
import time

import bpy

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.join(ROOT, "addon"))
sys.path.insert(0, os.path.join(os.environ.get("FT_BUILD_DIR", os.path.join(ROOT, "build")), "python"))

import freetalker_blender  # noqa: E402
from freetalker_blender.blender import cli, generate, native, rig  # noqa: E402

SPEECH = "Good morning everyone. Today I want to show you how a speaker moves while talking."

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
p = argparse.ArgumentParser()
p.add_argument("--presses", type=int, default=3)
p.add_argument("--preset", choices=("DRAFT", "FINAL"), help="a Steps preset (default DRAFT unless --steps is given)")
p.add_argument("--steps", type=int, help="denoising steps of the default model instead of a preset")
p.add_argument("--method", default="ddpm", choices=("ddpm", "ddim"))
p.add_argument("--threads", type=int, default=0)
args = p.parse_args(argv)
if args.preset and args.steps:
    p.error("--preset and --steps exclude each other")
if not args.steps:
    args.preset = args.preset or "DRAFT"


def demo_scene():
    folder = tempfile.mkdtemp(prefix="ft_latency_")
    subprocess.run(["espeak-ng", "-s", "150", "-w", os.path.join(folder, "addon_demo_speech.wav"), SPEECH], check=True)
    shutil.copy(os.path.join(ROOT, "assets", "examples", "addon_demo.json"), folder)
    bpy.ops.wm.read_homefile(use_empty=True)
    freetalker_blender.register()
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 24, 1.0
    rig.create_rig(bpy.context)
    cli.load_segments(scene, cli.read_timeline(os.path.join(folder, "addon_demo.json"), 24.0))
    return scene, folder


def main():
    scene, folder = demo_scene()
    if args.preset:
        scene.freetalker.steps_preset = args.preset
    chosen = generate.gather(scene, steps=args.steps, method=args.steps and args.method)
    setting = f"{os.path.basename(chosen.model)}, {chosen.steps} {chosen.method.upper()} steps" + (
        f", η {chosen.eta:g}" if chosen.eta else "") + (f", smoothing {chosen.smoothing:g}" if chosen.smoothing else "")
    print(f"bench addon latency: Blender {bpy.app.version_string}, demo talk 12 s at 24 fps, "
          f"{args.preset or 'steps'}: {setting}, threads {args.threads or 'all'}")
    print(f"{'press':>5} {'model':>7} {'gather s':>9} {'generate s':>11} {'sampling s':>11} {'keys s':>7} "
          f"{'first result s':>15}")
    engine = native.load_engine()
    for press in range(1, 2 * args.presses + 1):
        cold = press > args.presses  # the same presses again with the model pool emptied before each
        if cold:
            engine.clear_model_pool()
        t0 = time.perf_counter()
        request = generate.gather(scene, steps=args.steps, method=args.steps and args.method, threads=args.threads,
                                  seed=press)
        t1 = time.perf_counter()
        result = generate.run(request)
        t2 = time.perf_counter()
        generate.apply(scene, request, result)
        t3 = time.perf_counter()
        model = "reused" if result["report"].get("model_reused") else "loaded"
        sampling = result["report"]["seconds"]["sampling"]
        print(f"{press:>5} {model:>7} {t1 - t0:>9.2f} {t2 - t1:>11.2f} {sampling:>11.2f} {t3 - t2:>7.2f} {t3 - t0:>15.2f}",
              flush=True)
    shutil.rmtree(folder, ignore_errors=True)


main()
