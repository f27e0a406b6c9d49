"""Regenerating one segment and keeping the rest (issue 19 §2, engine/regenerate.h), from Python and the
CLI: frames outside the segment and its transitions are bit-identical to the base, a base of another
timeline is refused naming the mismatch."""
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import freetalker as ft

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLI = pathlib.Path(os.environ.get("FT_BUILD_DIR", ROOT / "build")) / "bin" / "freetalker"
TINY = ROOT / "assets" / "models" / "tiny-random.ftm"
FAST = dict(model=TINY, steps=3, method="ddim", threads=1)


def three(middle_seed=None, end=12.0):
    middle = {"start": 4.0, "end": 8.0, "text": "a person bows"}
    if middle_seed is not None:
        middle["seed"] = middle_seed
    return {"fps": 30, "seed": 7, "segments": [
        {"start": 0.0, "end": 4.0, "text": "a person waves"}, middle,
        {"start": 8.0, "end": end, "text": "a person claps"}]}


def outside(span, frames):
    keep = np.ones(frames, bool)
    keep[span[0]:span[1]] = False
    return keep


def test_regenerating_a_segment_keeps_every_other_frame_bit_identical():
    base = ft.generate(three(), **FAST)
    assert base["features"].shape == (240, 659) and base["features"].dtype == np.float32
    again = ft.generate(three(middle_seed=99), base=base, regenerate=[1], **FAST)
    info = again["report"]["regenerated"]
    assert info["segments"] == [1] and len(info["spans"]) == 1
    span = info["spans"][0]["frames"]
    assert 88 <= span[0] <= 90 and 270 <= span[1] <= 273  # 4-8 s ± the 1-s transition at 30 fps
    keep = outside(span, 360)
    for key in ("rotations", "translation", "poses", "joints"):
        assert np.array_equal(again[key][keep], base[key][keep]), key
        assert not np.array_equal(again[key][120:240], base[key][120:240]), key
    assert np.array_equal(again["segment"], base["segment"])


def test_a_base_of_another_timeline_is_refused_naming_the_problem():
    base = ft.generate(three(), **FAST)
    with pytest.raises(ValueError, match="another duration"):
        ft.generate(three(99, end=13.0), base=base, regenerate=[1], **FAST)
    with pytest.raises(ValueError, match=r"no segment at position 4 \(the timeline has 3 segments: positions 0–2\)"):
        ft.generate(three(99), base=base, regenerate=[4], **FAST)
    with pytest.raises(ValueError, match="key 'features' missing"):
        ft.generate(three(99), base={k: v for k, v in base.items() if k != "features"}, regenerate=[1], **FAST)
    with pytest.raises(ValueError, match="both base= .* and regenerate="):
        ft.generate(three(99), base=base, **FAST)


def run(*args, cwd=None):
    return subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True, cwd=cwd)


def test_cli_regenerate_keeps_the_base_npz_rows_verbatim(tmp_path):
    talk = tmp_path / "talk.json"
    talk.write_text(json.dumps(three()))
    common = ["-m", TINY, "--steps", "3", "--method", "ddim", "--threads", "1", "-q"]
    done = run("generate", talk, "-o", tmp_path / "base.npz", *common)
    assert done.returncode == 0, done.stderr
    talk.write_text(json.dumps(three(middle_seed=99)))
    done = run("generate", talk, "--base", tmp_path / "base.npz", "--regenerate", "2", "-o", tmp_path / "new.npz",
               "-o", tmp_path / "new.json", *common)  # the CLI numbers segments as messages do: 2 = the middle one
    assert done.returncode == 0, done.stderr
    assert "regenerated segment 2: frames" in done.stdout
    base, new = np.load(tmp_path / "base.npz"), np.load(tmp_path / "new.npz")
    span = json.loads((tmp_path / "new.json").read_text())["regenerated"]["spans"][0]["frames"]
    assert base["features"].shape == (240, 659)
    keep = outside(span, 360)
    for key in ("poses", "trans", "joints"):
        assert np.array_equal(new[key][keep], base[key][keep]), key
        assert not np.array_equal(new[key][120:240], base[key][120:240]), key
    # A base of another layout, and the options alone, are refused with the reason.
    talk.write_text(json.dumps(three(99, end=13.0)))
    done = run("generate", talk, "--base", tmp_path / "base.npz", "--regenerate", "2", "-o", tmp_path / "x.npz", *common)
    assert done.returncode == 1 and "another duration" in done.stderr, done.stderr
    for number, why in (("0", "--regenerate"), ("4", "has 3 segments (1–3)")):
        done = run("generate", talk, "--base", tmp_path / "base.npz", "--regenerate", number, "-o", tmp_path / "x.npz",
                   *common)
        assert done.returncode == 2 and why in done.stderr, done.stderr
    done = run("generate", talk, "--regenerate", "1", "-o", tmp_path / "x.npz", *common)
    assert done.returncode != 0 and "--base and --regenerate go together" in done.stderr, done.stderr
    assert not (tmp_path / "x.npz").exists()
