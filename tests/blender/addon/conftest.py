"""Fixtures for the add-on tests inside a real Blender (run through tests/blender/run.py): Debian's
`blender -b`, or Blender as a Python module (PyPI's bpy in a venv: `<venv>/bin/python tests/blender/run.py`).

Each test starts from Blender's factory scene (wm.read_homefile, as io_scene_psk_psa does) with the
add-on registered once per session from addon/ and the native module from FT_BUILD_DIR/python.
Generations use the tiny random model with few steps (4 DDIM steps, 1 thread) to stay fast.
What a Blender can do is detected, not read off its version: `BLENDER` (an executable to start, empty
under the module), `HAS_AUDIO` (built with Audaspace); tests that need what is missing skip saying so.
"""
import os
import subprocess
import sys
import tempfile

import bpy
import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
BUILD = os.environ.get("FT_BUILD_DIR", os.path.join(ROOT, "build"))
sys.path.insert(0, os.path.join(ROOT, "addon"))
sys.path.insert(0, os.path.join(BUILD, "python"))

import freetalker_blender  # noqa: E402
from freetalker_blender.blender import compat  # noqa: E402

TINY_MODEL = os.path.join(ROOT, "assets", "models", "tiny-random.ftm")
BLENDER = bpy.app.binary_path  # the Blender executable; "" when this is Blender as a Python module
HAS_AUDIO = compat.has_audio()
VERSION = bpy.app.version_string
needs_audio = pytest.mark.skipif(not HAS_AUDIO, reason=f"Blender {VERSION} is built without audio (Audaspace): "
                                                       "no sound strips or sound in movies")


def needs_executable(what: str):
    """Skips where this Blender is the bpy Python module: it has no executable to start `what` needs."""
    return pytest.mark.skipif(not BLENDER, reason=f"Blender {VERSION} is the bpy Python module: no Blender "
                                                  f"executable {what}")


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


# Blender as a module has no --factory-startup: an empty config folder keeps user preferences out the same way.
_FACTORY_CONFIG = tempfile.mkdtemp(prefix="ft-blender-config-")


def blender_command(script, args=(), blend=None):
    """The command running `script` (with `args` after "--") in a fresh headless Blender of the kind under test.

    `blend` is opened first the executable's way (`blender -b scene.blend -P …`), which only the executable has.
    """
    if BLENDER:
        return [BLENDER, "-b", *([str(blend)] if blend else []), "--factory-startup", "--python-exit-code", "1",
                "-P", str(script), "--", *map(str, args)]
    if blend:
        raise ValueError("the bpy module cannot open a .blend from its command line: use the script's own option")
    return [sys.executable, str(script), "--", *map(str, args)]


def run_blender(script, args=(), timeout=300, env=None, unset=(), blend=None):
    """Runs `script` in a separate headless Blender (the CLI, the installs) → CompletedProcess (text).

    `env` adds to this process's environment, `unset` names variables to leave out.
    """
    full_env = {k: v for k, v in dict(os.environ, **(env or {})).items() if k not in unset}
    if not BLENDER:
        full_env.setdefault("BLENDER_USER_CONFIG", _FACTORY_CONFIG)
    return subprocess.run(blender_command(script, args, blend), capture_output=True, text=True, timeout=timeout,
                          env=full_env)
