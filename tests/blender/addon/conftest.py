"""Fixtures for the add-on tests inside real `blender -b` (run through tests/blender/run.py).

Each test starts from Blender's factory scene (wm.read_homefile, as io_scene_psk_psa does) with the
add-on registered once per session from addon/ and the native module from FT_BUILD_DIR/python.
Generations use the tiny random model with few steps (4 DDIM steps, 1 thread) to stay fast.
"""
import os
import subprocess
import sys

import bpy
import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
BUILD = os.environ.get("FT_BUILD_DIR", os.path.join(ROOT, "build"))
sys.path.insert(0, os.path.join(ROOT, "addon"))
sys.path.insert(0, os.path.join(BUILD, "python"))

import freetalker_blender  # noqa: E402

TINY_MODEL = os.path.join(ROOT, "assets", "models", "tiny-random.ftm")
BLENDER = bpy.app.binary_path
FAST = dict(steps=4, method="ddim", threads=1, model=TINY_MODEL)


@pytest.fixture(scope="session", autouse=True)
def addon():
    freetalker_blender.register()
    yield freetalker_blender
    freetalker_blender.unregister()


@pytest.fixture(autouse=True)
def fresh_scene(addon):
    bpy.ops.wm.read_homefile(app_template="")
    scene = bpy.context.scene
    scene.render.fps, scene.render.fps_base = 24, 1.0
    scene.freetalker.method = "DDIM"
    scene.freetalker.steps_preset = "CUSTOM"
    scene.freetalker.custom_steps = 4
    scene.freetalker.threads = 1
    yield scene


@pytest.fixture(scope="session")
def speech_wav(tmp_path_factory):
    """Three seconds or so of speech synthesised by espeak-ng (no recording is committed)."""
    path = tmp_path_factory.mktemp("speech") / "speech.wav"
    subprocess.run(["espeak-ng", "-w", str(path), "Hello everyone, thank you for coming to this talk."], check=True)
    return str(path)


def add_segment(scene, start, end, text="", audio="", gamma=1.0, audio_offset=0.0):
    item = scene.freetalker.segments.add()
    item.start_frame, item.end_frame, item.text, item.audio = start, end, text, audio
    item.gamma, item.audio_offset = gamma, audio_offset
    return item


def run_blender(args, timeout=300, env=None):
    """A separate headless Blender (for the CLI and the zip install), factory settings."""
    full_env = dict(os.environ, **(env or {}))
    return subprocess.run([BLENDER, "-b", "--factory-startup", *args], capture_output=True, text=True,
                          timeout=timeout, env=full_env)
