"""The bad-input matrix of issue 21, end to end through the CLI and the Python module, the cases no
narrower test covers: each asserts the exit status (or exception), the message, and that no file was
changed or left behind. (Outputs that are inputs, wrong extensions, missing folders and seed ranges:
test_cli_outputs.py; Python paths, NaN and numpy values: test_input_validation.py; the headless
Blender CLI: tests/blender/addon/test_cli_outputs.py.)"""
import json
import math
import os
import pathlib
import signal
import subprocess
import wave

import numpy as np
import pytest

import freetalker as ft

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLI = pathlib.Path(os.environ.get("FT_BUILD_DIR", ROOT / "build")) / "bin" / "freetalker"
TINY = ROOT / "assets" / "models" / "tiny-random.ftm"
FAST = ["-m", TINY, "--steps", "2", "--method", "ddim", "--threads", "1"]


def run(*args):
    return subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True)


def files(folder):
    """Every file under `folder`, hidden temporaries included, with its bytes."""
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


def write_speech(path, rate, seconds=3.0):
    t = np.arange(int(rate * seconds)) / rate
    signal_ = (0.3 * np.sin(2 * math.pi * 180 * t) * (np.sin(2 * math.pi * 3 * t) > 0)).astype(np.float32)
    with wave.open(str(path), "wb") as f:
        f.setnchannels(1), f.setsampwidth(2), f.setframerate(rate)
        f.writeframes((signal_ * 32767).astype("<i2").tobytes())


def timeline(folder, body):
    path = folder / "talk.json"
    path.write_text(body if isinstance(body, str) else json.dumps(body))
    return path


SPEECH = [{"start": 0, "end": 2, "audio": "speech.wav"}]
CASES = {  # name: (timeline, extra arguments, exit status, message on stderr)
    "offset past the audio": ({"fps": 20, "segments": [dict(SPEECH[0], audio_offset=40.0)]}, [], 1,
                              "talk.json: segment 1: audio_offset 40.0 s is at or past the end of"),
    "duplicate key": ('{"fps": 20, "fps": 30, "segments": [{"start": 0, "end": 2, "text": "waves"}]}', [], 1,
                      "the key 'fps' is given twice"),
    "fps below one": ({"fps": 0.001, "segments": [{"start": 0, "end": 2, "text": "waves"}]}, [], 1,
                      "'fps' must be a number in [1, 1000]"),
    "audio is a folder": ({"fps": 20, "segments": [{"start": 0, "end": 2, "audio": "adir"}]}, [], 1,
                          "segment 1: audio file \"adir\" is a folder"),
    "second segment overlaps": ({"fps": 20, "segments": [{"start": 0, "end": 2, "text": "a"},
                                                         {"start": 1, "end": 3, "text": "b"}]}, [], 1,
                                "talk.json: segment 2: [1.0, 3.0) overlaps segment 1 [0.0, 2.0)"),
    "seed -1 on the command line": ({"fps": 20, "segments": [{"start": 0, "end": 2, "text": "a"}]},
                                    ["--seed", "-1"], 2, "--seed"),
}


@pytest.mark.parametrize("name", CASES)
def test_bad_inputs_fail_with_the_reason_and_write_nothing(name, tmp_path):
    body, extra, status, message = CASES[name]
    write_speech(tmp_path / "speech.wav", 16000)
    (tmp_path / "adir").mkdir()
    talk = timeline(tmp_path, body)
    before = files(tmp_path)
    done = run("generate", talk, "-o", tmp_path / "out.npz", "-o", tmp_path / "out.json", *FAST, *extra)
    assert done.returncode == status and message in done.stderr, done.stderr
    assert "internal error" not in done.stderr
    assert files(tmp_path) == before


def test_narrow_band_speech_is_warned_about_and_still_generates(tmp_path):
    write_speech(tmp_path / "speech.wav", 8000)
    talk = timeline(tmp_path, {"fps": 20, "segments": SPEECH})
    done = run("generate", talk, "-o", tmp_path / "out.json", *FAST)
    assert done.returncode == 0, done.stderr
    assert "warning: segment 1: the speech is sampled at 8000 Hz: narrow-band audio" in done.stderr
    assert "audio_warning" in json.loads((tmp_path / "out.json").read_text())["segments"][0]


def test_threads_beyond_the_cores_are_capped_and_said(tmp_path):
    talk = timeline(tmp_path, {"fps": 20, "segments": [{"start": 0, "end": 2, "text": "waves"}]})
    done = run("generate", talk, "-o", tmp_path / "out.json", *FAST[:-2], "--threads", "10000")
    assert done.returncode == 0, done.stderr
    notes = json.loads((tmp_path / "out.json").read_text())["notes"]
    assert any(n.startswith("threads: 10000 asked for, capped at this machine's") for n in notes), notes


def test_ctrl_c_while_generating_exits_130_and_writes_nothing(tmp_path):
    talk = timeline(tmp_path, {"fps": 20, "segments": [{"start": 0, "end": 60, "text": "waves"}]})
    before = files(tmp_path)
    process = subprocess.Popen([str(CLI), "generate", str(talk), "-o", str(tmp_path / "out.npz"), "-m", str(TINY),
                                "--steps", "1000", "--threads", "1"], stderr=subprocess.PIPE, text=True)
    seen = ""
    while "take" not in seen:  # progress is on stderr; Ctrl-C once sampling runs
        chunk = process.stderr.read(64)
        assert chunk, seen
        seen += chunk
    process.send_signal(signal.SIGINT)
    rest = process.stderr.read()
    assert process.wait(timeout=120) == 130, seen + rest
    assert "nothing written" in rest
    assert files(tmp_path) == before


@pytest.mark.parametrize("fps", [0.0, -20.0, float("nan"), float("inf")])
def test_decode_refuses_a_frame_rate_that_is_no_rate(fps):
    features = np.zeros((10, 659), dtype=np.float32)
    with pytest.raises(ValueError, match="fps"):
        ft.decode(features, fps=fps)
