"""`freetalker generate` streams its npz and BVH through spool files (tools/motion_spool.h), so a long
talk's memory stays flat: the streamed files must equal what the in-memory path gives byte for byte
(npz arrays, BVH text), and no spool may be left behind, after success, failure or Ctrl-C."""
import json
import os
import pathlib
import subprocess

import numpy as np

import freetalker as ft

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLI = pathlib.Path(os.environ.get("FT_BUILD_DIR", ROOT / "build")) / "bin" / "freetalker"
TINY = ROOT / "assets" / "models" / "tiny-random.ftm"
TALK = {"fps": 24, "seed": 4, "segments": [{"start": 0.0, "end": 7.0, "text": "waves"},
                                            {"start": 8.5, "end": 16.0, "text": "walks forward"},
                                            {"start": 16.0, "end": 19.3, "text": "bows"}]}


def test_streamed_outputs_equal_the_in_memory_ones(tmp_path):
    talk = tmp_path / "talk.json"
    talk.write_text(json.dumps(TALK))
    done = subprocess.run([str(CLI), "generate", str(talk), "-o", str(tmp_path / "out.npz"), "-o",
                           str(tmp_path / "out.bvh"), "-o", str(tmp_path / "copy.npz"), "-m", str(TINY), "--steps",
                           "3", "--method", "ddim", "--threads", "1", "-q"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert "463 frames at 24 fps" in done.stdout, done.stdout  # 19.3 s
    assert sorted(p.name for p in tmp_path.iterdir()) == ["copy.npz", "out.bvh", "out.npz", "talk.json"]  # no spool
    assert (tmp_path / "copy.npz").read_bytes() == (tmp_path / "out.npz").read_bytes()  # one spool, two outputs
    m = ft.generate(TALK, model=TINY, steps=3, method="ddim", threads=1)
    npz = np.load(tmp_path / "out.npz")
    assert sorted(npz.files) == ["features", "gender", "joints", "mocap_frame_rate", "poses", "segment", "trans"]
    assert np.array_equal(npz["poses"], m["poses"]) and np.array_equal(npz["trans"], m["translation"])
    assert np.array_equal(npz["joints"], m["joints"].astype(np.float32))
    assert np.array_equal(npz["features"], m["features"]) and np.array_equal(npz["segment"], m["segment"])
    assert float(npz["mocap_frame_rate"]) == 24.0 and str(npz["gender"]) == "neutral"
    clip = ft.MotionClip(m["rotations"], m["translation"], 24.0)
    ft.write_smplx_bvh(tmp_path / "memory.bvh", ft.smplx_skeleton(), clip)
    assert (tmp_path / "out.bvh").read_bytes() == (tmp_path / "memory.bvh").read_bytes()


def test_a_failing_run_leaves_no_spool(tmp_path):
    talk = tmp_path / "talk.json"
    talk.write_text(json.dumps(dict(TALK, segments=[{"start": 0, "end": 4, "audio": "notes.wav"}])))
    (tmp_path / "notes.wav").write_text("not audio")
    done = subprocess.run([str(CLI), "generate", str(talk), "-o", str(tmp_path / "out.npz"), "-m", str(TINY),
                           "--steps", "2"], capture_output=True, text=True)
    assert done.returncode == 1 and "segment 1:" in done.stderr, done.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["notes.wav", "talk.json"]
