"""`freetalker card`: prints a model's card and merges a JSON object into it, keeping the model usable."""
import json
import os
import pathlib
import shutil
import subprocess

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
