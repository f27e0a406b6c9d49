"""The CLI's output policy (docs/TIMELINE.md "The output policy"): outputs that would eat an input, wrong
extensions, missing folders and usage errors are refused before any work, and nothing is left behind."""
import json
import os
import pathlib
import subprocess
import threading

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLI = pathlib.Path(os.environ.get("FT_BUILD_DIR", ROOT / "build")) / "bin" / "freetalker"
TINY = ROOT / "assets" / "models" / "tiny-random.ftm"


def run(*args, cwd=None):
    return subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True, cwd=cwd)


@pytest.fixture
def talk(tmp_path):
    path = tmp_path / "talk.json"
    path.write_text(json.dumps({"fps": 30, "segments": [{"start": 0, "end": 2, "text": "waves"}]}))
    return path


def snapshot(folder):
    return {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file() and not p.is_symlink()}


def test_an_output_that_is_an_input_is_refused_and_the_input_kept(talk, tmp_path):
    before = snapshot(tmp_path)
    for out in (talk, f"./{talk.name}", tmp_path / "link.json"):
        if str(out).endswith("link.json"):
            os.symlink(talk, out)
        done = run("generate", talk.name, "-o", out, "-m", TINY, "--steps", "2", cwd=tmp_path)
        assert done.returncode == 1 and "is the input file" in done.stderr, done.stderr
    assert snapshot(tmp_path) == before  # the symlink is no regular file; nothing else appeared
    model_copy = tmp_path / "m.ftm"
    model_copy.write_bytes(TINY.read_bytes())
    done = run("generate", talk, "-o", model_copy.with_suffix(".npz"), "-o", tmp_path / "m.ftm", "-m", model_copy)
    assert done.returncode == 1 and "must end in .npz, .bvh, .json" in done.stderr


def test_bad_outputs_fail_before_any_work_with_the_reason(talk, tmp_path):
    cases = {
        "nowhere/out.npz": "nowhere does not exist",
        "out.txt": "must end in .npz, .bvh, .json",
        "adir.npz": "is a folder, not a file",
    }
    (tmp_path / "adir.npz").mkdir()
    for out, message in cases.items():
        done = run("generate", talk, "-o", tmp_path / out, "-m", TINY, "--steps", "2")
        assert done.returncode == 1 and message in done.stderr, (out, done.stderr)
    done = run("generate", talk, "-o", tmp_path / "a.npz", "-o", tmp_path / "a.npz", "-m", TINY, "--steps", "2")
    assert "the same output is named twice" in done.stderr
    assert not list(tmp_path.glob("*.tmp*")) and not (tmp_path / "a.npz").exists()


def test_features_and_audio_never_overwrite_their_input(tmp_path, shared):
    motion = tmp_path / "clip.npz"
    motion.write_bytes((shared / "data" / "beat2" / "2_scott_0_1_1.npz").read_bytes())
    before = motion.read_bytes()
    for out in (motion, tmp_path / "clip.bvh"):
        done = run("features", motion, "-o", out)
        assert done.returncode == 1 and ("is the input file" in done.stderr or "must end in .npy" in done.stderr)
    assert motion.read_bytes() == before
    wav = tmp_path / "speech.wav"
    subprocess.run(["espeak-ng", "-w", str(wav), "Hello there."], check=True)
    for out, message in ((wav, "must end in .npy"), (tmp_path / "f.txt", "must end in .npy")):
        done = run("audio", wav, "-o", out)
        assert done.returncode == 1 and message in done.stderr
    done = run("audio", wav, "-o", tmp_path / "f.npy", "--pitch", tmp_path / "f.npy")
    assert done.returncode == 1  # the pitch CSV needs .csv, and not the same file twice
    assert sorted(p.name for p in tmp_path.iterdir()) == ["clip.npz", "speech.wav"]


def test_seeds_outside_the_range_are_usage_errors(talk, tmp_path):
    for seed in ("-1", str(2 ** 63), "abc"):
        done = run("generate", talk, "-o", tmp_path / "o.npz", "-m", TINY, "--steps", "2", "--seed", seed)
        assert done.returncode == 2 and "--seed" in done.stderr, done.stderr
    assert not (tmp_path / "o.npz").exists()


def test_two_runs_writing_the_same_report_both_succeed(talk, tmp_path):
    report = tmp_path / "report.json"
    results = []

    def one():
        results.append(run("generate", talk, "-o", report, "-m", TINY, "--steps", "2", "-q"))

    threads = [threading.Thread(target=one) for _ in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert [r.returncode for r in results] == [0, 0], [r.stderr for r in results]
    json.loads(report.read_text())  # complete JSON, not a mix of the two
    assert not list(tmp_path.glob(".*tmp*"))


def test_a_model_that_is_a_folder_says_so(talk, tmp_path):
    done = run("generate", talk, "-o", tmp_path / "o.npz", "-m", tmp_path, "--steps", "2")
    assert done.returncode == 1 and "it is a folder, not a file" in done.stderr
    assert "internal error" not in done.stderr
