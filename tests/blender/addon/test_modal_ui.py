"""The modal Generate operator and undo in a real Blender window under Xvfb (ui_modal_session.py drives it).

Skipped, with the reason shown, where xvfb-run is missing (./setup.sh installs the xvfb package) and
under Blender as a Python module, which has no executable to open a window with (the headless undo and
cancel tests in test_generate.py run everywhere).
"""
import json
import os
import shutil
import subprocess

import bpy
import pytest

from conftest import needs_executable

SESSION = os.path.join(os.path.dirname(__file__), "ui_modal_session.py")


@needs_executable("to open a window for the modal operator")
@pytest.mark.skipif(shutil.which("xvfb-run") is None, reason="xvfb-run not installed: no window for the modal test")
def test_generate_runs_modal_in_a_window_and_esc_cancels_cleanly(tmp_path):
    out = tmp_path / "modal.json"
    done = subprocess.run(["xvfb-run", "-a", "-s", "-screen 0 1280x720x24", bpy.app.binary_path, "--factory-startup",
                           "--enable-event-simulate", "-P", SESSION, "--", str(out)],
                          capture_output=True, text=True, timeout=300, cwd=str(tmp_path))
    assert out.exists(), done.stdout[-3000:] + done.stderr[-3000:]
    log = json.loads(out.read_text())
    assert log["ok"], log
    assert log["invoke"] == ["RUNNING_MODAL"] and log["second_invoke"] == ["RUNNING_MODAL"]
    # The first take: a new action with one key per frame, written when the worker finished.
    assert log["first_action"].startswith("FreeTalker ") and log["first_frames"] == [1.0, 144.0]
    assert log["first_keys"] == [144]
    # The second take was cancelled with Esc mid-way, while Blender's timers kept firing (a live UI) ...
    assert log["ticks_while_running"] >= 5 and any("pressed Esc" in e for e in log["events"])
    # ... and left nothing behind: same actions, markers, report; the first take still on the rig.
    assert log["actions_after_cancel"] == log["actions_before_cancel"]
    assert log["markers_after_cancel"] == log["markers_before_cancel"]
    assert log["report_after_cancel"] == log["report_before_cancel"]
    assert log["rig_action_after_cancel"] == log["first_action"]
    # Generate is one undo step: Ctrl+Z takes the take off the rig and keeps the segment list.
    assert log["undo"] == ["FINISHED"] and log["rig_action_after_undo"] is None and log["segments_after_undo"] == 2
