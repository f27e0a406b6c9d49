"""`freetalker convert`: the CLI writes a loadable dataset, prints its summary and lists bad files."""
import json
import os
import pathlib
import subprocess

import numpy as np

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLI = pathlib.Path(os.environ.get("FT_BUILD_DIR", ROOT / "build")) / "bin" / "freetalker"


def run(*args):
    return subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True)


def test_convert_beat2_then_append_bvh(tmp_path, shared):
    out = tmp_path / "data"
    r = run("convert", "beat2", shared / "data/beat2", "--out", out, "--caption", "a person talks and gestures")
    assert r.returncode == 0, r.stderr
    assert "converted 1 clip" in r.stdout and "1 with audio" in r.stdout
    assert "2_scott_0_1_1.npz" in r.stderr  # progress line
    motion = np.load(out / "motion/2_scott_0_1_1.npy")
    audio = np.load(out / "audio/2_scott_0_1_1.npy")
    assert motion.shape[1] == 659 and audio.shape == (motion.shape[0], 1133)

    bad = tmp_path / "bad.bvh"
    bad.write_text("HIERARCHY\n")
    r = run("convert", "bvh", shared / "data/cmu/131_01.bvh", bad, "--out", out, "--append",
            "--captions", shared / "data/cmu/descriptions.csv")
    assert r.returncode == 0, r.stderr
    assert "skipped 1 file" in r.stdout and "bad.bvh" in r.stdout
    manifest = json.loads((out / "dataset.json").read_text())
    clips = {c["id"]: c for c in manifest["clips"]}
    assert set(clips) == {"2_scott_0_1_1", "131_01"}
    assert clips["2_scott_0_1_1"]["captions"] == ["a person talks and gestures"]
    assert clips["131_01"]["source"] == "bvh" and clips["131_01"]["captions"][0].startswith("Start Walk Stop")
    assert np.load(out / "stats/mean.npy").shape == (659,)


def test_convert_refuses_an_existing_dataset_and_all_bad_input(tmp_path, shared):
    out = tmp_path / "data"
    assert run("convert", "joints", shared / "data/humanml3d/new_joints/012314.npy", "--out", out).returncode == 0
    r = run("convert", "joints", shared / "data/humanml3d/new_joints/012314.npy", "--out", out)
    assert r.returncode == 1 and "--append" in r.stderr
    r = run("convert", "bvh", shared / "data/cmu/descriptions.csv", "--out", tmp_path / "none")
    assert r.returncode == 1 and "nothing converted" in r.stderr and "descriptions.csv" in r.stderr
    assert not (tmp_path / "none").exists()


def test_convert_smartbody_and_asf_write_captioned_clips_that_pass_the_gate(tmp_path, shared):
    sb = shared / "data" / "smartbody" / "PNGestures"
    done = run("convert", "smartbody", sb, "--out", tmp_path / "sb", "--positions")
    assert done.returncode == 0, done.stderr
    assert "plausibility gate: 32 passed, 0 failed" in done.stdout + done.stderr
    data = json.loads((tmp_path / "sb" / "dataset.json").read_text())
    captions = {c["id"]: c["captions"][0] for c in data["clips"]}
    assert captions["PNGestures_pointleft2"] == "a person points to the left with the right hand"
    assert len(list((tmp_path / "sb" / "positions").glob("*.npy"))) == 32
    labels = json.loads((tmp_path / "sb" / "labels.json").read_text())
    assert {c["action"] for c in labels["clips"]} >= {"pointleft2", "idle2"}  # raw labels kept

    folder = shared / "data" / "hdm05" / "amc"
    # bd_001 passes the gate; tr_019's hands, propping the body, reach 20 cm below its feet (DATASETS.md).
    amc = [folder / "HDM_bd_lieDownFloor_001_120.amc", folder / "HDM_tr_lieDownFloor_019_120.amc",
           sorted(folder.glob("*squat*"))[0]]
    warned = run("convert", "asf", *amc, "--out", tmp_path / "hdm", "--source", "hdm05")
    strict = run("convert", "asf", *amc, "--out", tmp_path / "hdm-strict", "--source", "hdm05", "--strict")
    assert warned.returncode == 0 and strict.returncode == 0, strict.stderr
    kept = json.loads((tmp_path / "hdm" / "dataset.json").read_text())["clips"]
    refused = json.loads((tmp_path / "hdm-strict" / "dataset.json").read_text())["clips"]
    assert len(kept) == 3 and [c["id"] for c in kept if c["id"] not in {r["id"] for r in refused}] == \
        ["HDM_tr_lieDownFloor_019_120"]
    assert "implausible motion, refused (--strict)" in strict.stdout + strict.stderr
