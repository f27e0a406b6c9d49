import os
import pathlib
import subprocess

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLI = pathlib.Path(os.environ.get("FT_BUILD_DIR", ROOT / "build")) / "bin" / "freetalker"


def run(*args):
    return subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True)


def test_help_lists_every_subcommand():
    top = run("--help")
    assert top.returncode == 0
    for sub in ("features", "info", "train", "bench"):
        assert sub in top.stdout
        r = run(sub, "--help")
        assert r.returncode == 0 and "Usage" in r.stdout


def test_features_writes_a_659_matrix(tmp_path, shared):
    out = tmp_path / "feats.npy"
    r = run("features", shared / "data/beat2/2_scott_0_1_1.npz", "--out", out)
    assert r.returncode == 0, r.stderr
    feats = np.load(out)
    assert feats.dtype == np.float32 and feats.shape == (1270, 659)
    info = run("info", out)
    assert info.returncode == 0 and "659-d motion features" in info.stdout


def test_info_describes_motion_and_bvh(shared):
    r = run("info", shared / "data/beat2/2_scott_0_1_1.npz")
    assert r.returncode == 0
    assert "1906 frames at 30 fps" in r.stdout and "Y up" in r.stdout
    r = run("info", shared / "data/cmu/01_01.bvh")
    assert r.returncode == 0 and "31 joints" in r.stdout


def test_bad_input_is_a_clear_error(tmp_path):
    bad = tmp_path / "broken.npz"
    bad.write_bytes(b"not a zip")
    r = run("features", bad, "--out", tmp_path / "x.npy")
    assert r.returncode == 1
    assert "broken.npz" in r.stderr and "error" in r.stderr
    assert not (tmp_path / "x.npy").exists()


def test_info_describes_the_tiny_model():
    r = run("info", ROOT / "assets/models/tiny-random.ftm")
    assert r.returncode == 0, r.stderr
    assert "FreeTalker model file, format 1" in r.stdout and "latent_dim: 32" in r.stdout


def test_train_on_a_missing_dataset_names_it(tmp_path):
    r = run("train", tmp_path / "no-such-dataset", "--model", tmp_path / "m.ftm", "--steps", "1")
    assert r.returncode != 0
    assert "no-such-dataset" in r.stderr
    assert not (tmp_path / "m.ftm").exists()
