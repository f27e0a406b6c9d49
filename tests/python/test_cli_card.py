"""`freetalker card`: prints a model's card and merges a JSON object into it, keeping the model usable; and
tools/make_model_card.py --draft, which writes a distilled student's card from an eval run."""
import json
import os
import pathlib
import shutil
import subprocess
import sys

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLI = pathlib.Path(os.environ.get("FT_BUILD_DIR", ROOT / "build")) / "bin" / "freetalker"


def run(*args):
    return subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True)


def test_card_prints_merges_and_removes_keys(tmp_path):
    model = tmp_path / "m.ftm"
    shutil.copy(ROOT / "assets/models/tiny-random.ftm", model)
    card = json.loads(run("card", model).stdout)
    assert card["name"] == "tiny-random"
    patch = tmp_path / "patch.json"
    patch.write_text(json.dumps({"name": "renamed", "metrics": {"fd": 1.5}, "purpose": None}))
    r = run("card", model, "--merge", patch, "--out", tmp_path / "out.ftm")
    assert r.returncode == 0, r.stderr
    assert json.loads(run("card", model).stdout) == card          # --out leaves the input alone
    merged = json.loads(run("card", tmp_path / "out.ftm").stdout)
    assert merged["name"] == "renamed" and merged["metrics"] == {"fd": 1.5} and "purpose" not in merged
    assert run("info", tmp_path / "out.ftm").returncode == 0    # still a valid model file
    patch.write_text("[1, 2]")
    r = run("card", model, "--merge", patch)
    assert r.returncode == 1 and "patch.json" in r.stderr and "object" in r.stderr


def test_the_draft_card_records_the_students_setting_and_its_own_metrics(tmp_path):
    data = tmp_path / "synth"
    assert run("synth", "--out", data, "--clips", 40, "--seed", 5, "-q").returncode == 0
    teacher, student = tmp_path / "default.ftm", tmp_path / "draft.ftm"
    shutil.copy(ROOT / "tests/data/models/synth-small.ftm", teacher)
    made_for = tmp_path / "distillation.json"
    made_for.write_text(json.dumps({"distillation": {"teacher": "default.ftm", "substeps": 4, "guidance": {"gamma_max": 4},
                                                     "sampling": {"method": "ddim", "steps": 2}}}))
    assert run("card", teacher, "--merge", made_for, "--out", student).returncode == 0
    r = run("eval", teacher, "--data", data, "--out", tmp_path / "eval", "--compare", student, "--compare-steps", 2,
            "--compare-method", "ddim", "--compare-smoothing", 0.6, "--steps", 3, "--clips", 4, "--baselines", "none",
            "--sweep-clips", 0, "--seam-segments", 0, "--no-plots", "-q")
    assert r.returncode == 0, r.stderr
    tool = [sys.executable, str(ROOT / "tools/make_model_card.py")]
    made = subprocess.run([*tool, str(student), "--data", str(data), "--eval", str(tmp_path / "eval/eval.json"),
                           "--subject", "draft", "--draft", "0.6", "--cli", str(CLI)], capture_output=True, text=True)
    assert made.returncode == 0, made.stderr
    card = json.loads(run("card", student).stdout)
    assert card["name"] == "draft"
    assert card["distillation"] == {"teacher": "default.ftm", "substeps": 4, "guidance": {"gamma_max": 4},
                                    "sampling": {"method": "ddim", "steps": 2, "smoothing": 0.6}}
    assert "guidance-aware, γ in [0, 4]" in card["description"] and "--distill-guidance 4" in card["recipe"]
    report = json.loads((tmp_path / "eval/eval.json").read_text())
    assert card["metrics"]["sampling"] == report["compare_sampling"]          # the student's setting, not the teacher's
    assert card["metrics"]["frechet_kinetic"] == report["subjects"]["draft"]["held_out"]["frechet_kinetic"]
    not_distilled = subprocess.run([*tool, str(teacher), "--data", str(data), "--eval", str(tmp_path / "eval/eval.json"),
                                    "--draft", "0.6", "--cli", str(CLI)], capture_output=True, text=True)
    assert not_distilled.returncode != 0 and "needs a distilled model" in not_distilled.stderr
