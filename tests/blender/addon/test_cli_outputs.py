"""The headless CLI's output policy and Ctrl-C (core/output_set.py, core/interrupts.py): an output that
is an input, has the wrong extension or lies in a missing folder is refused before any work; a failure
or Ctrl-C leaves no new file and no temporary; Ctrl-C exits 130, under `blender -b` too."""
import json
import os
import signal
import subprocess

import pytest

from conftest import TINY_MODEL, blender_command, run_blender
from freetalker_blender.blender import cli, exports

CLI = os.path.join(os.path.dirname(cli.__file__), "..", "cli.py")
FAST_ARGS = ["--steps", "4", "--method", "ddim", "--threads", "1", "--model", TINY_MODEL]


@pytest.fixture
def folder(tmp_path):
    (tmp_path / "talk.json").write_text(json.dumps({"fps": 12, "segments": [{"start": 0, "end": 4, "text": "waves"}]}))
    return tmp_path


def snapshot(folder):
    """Every file under `folder` (hidden temporaries included) with its bytes."""
    return {p.relative_to(folder).as_posix(): p.read_bytes() for p in folder.rglob("*") if p.is_file()}


@pytest.mark.parametrize("option, name, message", [
    ("--save", "talk.json", "--save {f}/talk.json: the output must end in .blend"),
    ("--save", "talk.blend", "this is the input file"),             # the timeline, named .blend
    ("--bvh", "talk.npz", "--bvh {f}/talk.npz: the output must end in .bvh"),
    ("--npz", "missing/out.npz", "the folder {f}/missing does not exist"),
    ("--render", "out.gif", "--render {f}/out.gif: the output must end in .mp4 or .mkv or .mov or .avi or .png"),
    ("--fbx", "sub", "--fbx {f}/sub: the output must end in .fbx"),
])
def test_bad_outputs_are_refused_before_any_work(folder, option, name, message):
    if name == "talk.blend":
        os.rename(folder / "talk.json", folder / "talk.blend")
    (folder / "sub").mkdir()
    before = snapshot(folder)
    timeline = folder / ("talk.blend" if name == "talk.blend" else "talk.json")
    done = run_blender(CLI, [timeline, option, folder / name, *FAST_ARGS])
    assert done.returncode == 1, done.stdout[-1500:] + done.stderr[-1500:]
    assert message.format(f=folder) in done.stderr
    assert "first take" not in done.stdout  # refused before generating
    assert snapshot(folder) == before


def test_an_output_over_a_segments_speech_is_refused(folder, speech_wav):
    speech = folder / "speech.wav"
    speech.write_bytes(open(speech_wav, "rb").read())
    (folder / "talk.json").write_text(json.dumps({"fps": 12, "segments": [{"start": 0, "end": 2, "audio": "speech.wav"}]}))
    renamed = folder / "speech.png"
    os.symlink(speech, renamed)  # the same file under another name
    done = run_blender(CLI, [folder / "talk.json", "--render", renamed, *FAST_ARGS])
    assert done.returncode == 1 and "this is the input file" in done.stderr
    assert speech.read_bytes() == open(speech_wav, "rb").read()


def test_a_failing_output_leaves_no_file_and_no_temporary(folder, monkeypatch):
    def broken_fbx(rig, path):
        with open(path, "wb") as f:
            f.write(b"half an FBX")
        raise exports.ExportError("the disk is full (simulated)")
    monkeypatch.setitem(exports.EXPORTERS, ".fbx", broken_fbx)
    before = snapshot(folder)
    status = cli.main([str(folder / "talk.json"), "--bvh", str(folder / "out.bvh"), "--save", str(folder / "out.blend"),
                       "--fbx", str(folder / "out.fbx"), *FAST_ARGS])
    assert status == 1
    assert snapshot(folder) == before  # neither the BVH written before the failure nor any temporary


def test_all_outputs_land_together(folder):
    done = run_blender(CLI, [folder / "talk.json", "--bvh", folder / "out.bvh", "--npz", folder / "out.npz",
                             "--save", folder / "out.blend", *FAST_ARGS])
    assert done.returncode == 0, done.stderr[-1500:]
    assert sorted(snapshot(folder)) == ["out.blend", "out.bvh", "out.npz", "talk.json"]
    assert all(f"FreeTalker: wrote {folder / n}" in done.stdout for n in ("out.bvh", "out.npz", "out.blend"))


def test_ctrl_c_while_generating_exits_130_and_writes_nothing(folder):
    (folder / "talk.json").write_text(json.dumps({"fps": 12, "segments": [{"start": 0, "end": 30, "text": "waves"}]}))
    before = snapshot(folder)
    command = blender_command(CLI, [folder / "talk.json", "--save", folder / "out.blend", "--bvh", folder / "out.bvh",
                                    "--steps", "1000", "--threads", "1", "--model", TINY_MODEL])
    process = subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    lines = []
    for line in process.stdout:  # one Ctrl-C as soon as sampling runs
        lines.append(line)
        if "first take" in line and len([x for x in lines if "first take" in x]) == 1:
            process.send_signal(signal.SIGINT)
    assert process.wait(timeout=120) == 130, "".join(lines[-20:])
    output = "".join(lines)
    assert "stopping after the current step" in output and "cancelled: nothing was written" in output
    assert "done 100%" not in output  # generation stopped, it did not run on to the end
    assert snapshot(folder) == before
