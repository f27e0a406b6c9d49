"""`freetalker eval`: metrics of a trained model and the two baselines on a synthetic held-out split,
written as eval.json and PNG plots, with clear errors for a dataset it cannot evaluate."""
import json
import os
import pathlib
import subprocess

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLI = pathlib.Path(os.environ.get("FT_BUILD_DIR", ROOT / "build")) / "bin" / "freetalker"
MODEL = ROOT / "tests/data/models/synth-small.ftm"   # trained on the text-only choreographer corpus


def run(*args):
    return subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True, timeout=600)


def test_eval_writes_json_and_plots_and_the_trained_model_beats_random_weights(tmp_path):
    data = tmp_path / "synth"
    r = run("synth", "--out", data, "--clips", 300, "--seed", 31, "--speech-fraction", 0.2, "-q")
    assert r.returncode == 0, r.stderr
    out = tmp_path / "eval"
    r = run("eval", MODEL, "--data", data, "--out", out, "--clips", 16, "--steps", 10,
            "--sweep-clips", 1, "--seam-segments", 4, "--threads", 2)
    assert r.returncode == 0, r.stderr
    assert "FD kinetic" in r.stdout and "held-out phrasings" in r.stdout
    report = json.loads((out / "eval.json").read_text())
    assert report["format"] == "freetalker-eval"
    assert report["held_out_sources"]["synthetic_text"] == 16 and report["held_out_sources"]["synthetic_speech"] > 3
    subjects = report["subjects"]
    assert set(subjects) == {"model", "untrained", "nearest"}
    # The fixture model never heard speech: compare on the text clips it was trained for.
    model = subjects["model"]["held_out_by_source"]["synthetic_text"]
    untrained = subjects["untrained"]["held_out_by_source"]["synthetic_text"]
    # Random weights jitter: their acceleration is several times the mocap's; the trained model's is near it.
    assert abs(model["acceleration"]["ratio"] - 1) < abs(untrained["acceleration"]["ratio"] - 1)
    assert model["ssim"]["mean"] > untrained["ssim"]["mean"] + 0.1
    # (FD is not compared here: over 16 clips it is dominated by how fast the few walking clips walk.)
    assert subjects["model"]["phrasings"]["accuracy"] > subjects["untrained"]["phrasings"]["accuracy"]
    assert [c["gamma"] for c in subjects["model"]["gamma_sweep"]["curve"]] == [0, 0.25, 0.5, 0.75, 1, 2, 4]
    assert subjects["model"]["seams"]["transitions"] == 3
    assert len(subjects["model"]["phrasings"]["per_action"]) == 29
    for name in ("metrics.png", "gamma_sweep.png", "phrasings.png"):
        png = (out / name).read_bytes()
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000, name


def test_eval_without_labels_skips_the_classifier_and_names_bad_options(tmp_path):
    data = tmp_path / "synth"
    assert run("synth", "--out", data, "--clips", 60, "--seed", 2, "-q").returncode == 0
    (data / "labels.json").unlink()   # as a converted real corpus: no action labels
    r = run("eval", MODEL, "--data", data, "--out", tmp_path / "eval", "--steps", 2, "--baselines", "none", "--no-plots")
    assert r.returncode == 0, r.stderr
    report = json.loads((tmp_path / "eval" / "eval.json").read_text())
    assert report["classifier"] is None
    model = report["subjects"]["model"]
    assert "frechet_kinetic" in model["held_out"] and "action_accuracy" not in model["held_out"]
    assert "phrasings" not in model and "gamma_sweep" not in model and "seams" in model
    r = run("eval", MODEL, "--data", data, "--baselines", "oracle", "--steps", 2)
    assert r.returncode == 1 and "oracle" in r.stderr
    r = run("eval", MODEL, "--data", data, "--steps", 2, "--method", "ddim", "--eta", 2)
    assert r.returncode == 1 and "'eta' must lie in [0, 1]" in r.stderr
    r = run("eval", MODEL, "--data", data, "--out", tmp_path / "eta", "--steps", 2, "--method", "ddim", "--eta", 0.5,
            "--compare", MODEL, "--compare-eta", 0, "--baselines", "none", "--no-plots", "--seam-segments", 0)
    assert r.returncode == 0, r.stderr
    report = json.loads((tmp_path / "eta" / "eval.json").read_text())
    assert (report["sampling"]["eta"], report["compare_sampling"]["eta"]) == (0.5, 0.0)
    r = run("eval", MODEL, "--data", tmp_path / "nowhere", "--steps", 2)
    assert r.returncode != 0 and "nowhere" in r.stderr
