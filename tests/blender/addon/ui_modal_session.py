"""Drives the modal Generate operator in a REAL Blender window (run under Xvfb by test_modal_ui.py).

    xvfb-run -a blender --factory-startup --enable-event-simulate -P ui_modal_session.py -- OUT.json

Background mode has no event loop, so this is the only way to exercise the modal path: invoke
Generate as the button does, let the timers run while the UI stays live, press Esc for real
(window.event_simulate), then Undo. Writes what happened to OUT.json, then quits Blender.
"""
import json
import os
import sys
import time

import bpy

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "addon"))
sys.path.insert(0, os.path.join(os.environ.get("FT_BUILD_DIR", os.path.join(ROOT, "build")), "python"))
import freetalker_blender  # noqa: E402
from freetalker_blender.blender import compat, generate, ops_generate  # noqa: E402

OUT = sys.argv[sys.argv.index("--") + 1]
log = {"events": []}
state = {"phase": "start", "t0": time.monotonic(), "ticks_while_running": 0}


def note(text):
    log["events"].append(f"{time.monotonic() - state['t0']:.2f} {text}")


def view3d():
    window = bpy.context.window_manager.windows[0]
    area = next(a for a in window.screen.areas if a.type == "VIEW_3D")
    return window, area, next(r for r in area.regions if r.type == "WINDOW")


def invoke_generate():
    window, area, region = view3d()
    with bpy.context.temp_override(window=window, area=area, region=region):
        return bpy.ops.freetalker.generate("INVOKE_DEFAULT")


def finish(ok, why=""):
    log["ok"], log["why"] = ok, why
    with open(OUT, "w") as f:
        json.dump(log, f, indent=1)
    bpy.ops.wm.quit_blender()


def tick():
    try:
        return step()
    except Exception as e:  # a broken session must end, not hang until the test's timeout
        import traceback
        finish(False, f"{type(e).__name__}: {e}\n{traceback.format_exc()}")
        return None


def paced(run):
    """The same native run with every progress report 20 ms late, so a cancel cannot miss it on a fast machine."""
    def paced_run(request, progress=None, cancel=None):
        def late(stage, fraction):
            time.sleep(0.02)
            if progress:
                progress(stage, fraction)
        return run(request, late, cancel)
    return paced_run


def step():
    scene = bpy.context.scene
    rig = scene.freetalker.target
    if time.monotonic() - state["t0"] > 240:
        finish(False, f"timed out in phase {state['phase']}")
        return None
    phase = state["phase"]
    if phase == "start":
        window, area, region = view3d()
        with bpy.context.temp_override(window=window, area=area, region=region):
            bpy.ops.ed.undo_push(message="rig and segments")  # what Undo after Generate returns to
        log["invoke"] = sorted(invoke_generate())
        state["phase"] = "running"
        note("invoked Generate")
    elif phase == "running":
        if ops_generate.is_running():
            state["ticks_while_running"] += 1  # the UI's own timers keep firing: Blender is responsive
            return 0.05
        action = rig.animation_data.action if rig.animation_data else None
        log["first_action"] = action.name if action else None
        log["first_frames"] = list(action.frame_range) if action else None
        curves = compat.action_fcurves(action, compat.current_slot(rig)) if action else []
        log["first_keys"] = sorted({len(c.keyframe_points) for c in curves})
        log["actions_before_cancel"] = sorted(a.name for a in bpy.data.actions)
        log["markers_before_cancel"] = sorted((m.name, m.frame) for m in scene.timeline_markers)
        log["report_before_cancel"] = scene.freetalker.last_report
        scene.freetalker.steps_preset = "FINAL"  # 1000 steps: long enough to press Esc in the middle ...
        generate.run = paced(generate.run)  # ... even where the tiny model would finish between two ticks
        note("first generation finished")
        log["second_invoke"] = sorted(invoke_generate())
        state["phase"] = "cancel"
    elif phase == "cancel":
        if not ops_generate.is_running():
            finish(False, "the second generation ended before Esc")
            return None
        state["ticks_while_running"] += 1
        if ops_generate.job_fraction() > 0.0 and state["ticks_while_running"] >= 5:
            window, _area, _region = view3d()
            window.event_simulate(type="ESC", value="PRESS")
            window.event_simulate(type="ESC", value="RELEASE")
            note(f"pressed Esc at {100 * ops_generate.job_fraction():.0f}%")
            log["ticks_while_running"] = state["ticks_while_running"]
            state["phase"] = "cancelled"
    elif phase == "cancelled":
        if ops_generate.is_running():
            return 0.05
        note("cancelled")
        log["actions_after_cancel"] = sorted(a.name for a in bpy.data.actions)
        log["markers_after_cancel"] = sorted((m.name, m.frame) for m in scene.timeline_markers)
        log["report_after_cancel"] = scene.freetalker.last_report
        log["rig_action_after_cancel"] = rig.animation_data.action.name
        window, area, region = view3d()
        with bpy.context.temp_override(window=window, area=area, region=region):
            log["undo"] = sorted(bpy.ops.ed.undo())  # one step back: before the first Generate
        state["phase"] = "undone"
    elif phase == "undone":
        rig = bpy.data.objects["SMPLX-neutral"]  # undo replaced every data-block: look them up again
        log["rig_action_after_undo"] = rig.animation_data.action.name if rig.animation_data and \
            rig.animation_data.action else None
        log["segments_after_undo"] = len(bpy.context.scene.freetalker.segments)
        finish(True)
        return None
    return 0.05


freetalker_blender.register()
scene = bpy.context.scene
scene.render.fps = 24
window, area, region = view3d()
with bpy.context.temp_override(window=window, area=area, region=region):
    bpy.ops.freetalker.add_rig()
for start, end, text in ((1, 73, "a person waves"), (73, 145, "walks forward")):
    segment = scene.freetalker.segments.add()
    segment.start_frame, segment.end_frame, segment.text = start, end, text
settings = scene.freetalker
settings.steps_preset, settings.custom_steps, settings.method, settings.threads = "CUSTOM", 8, "DDIM", 1
bpy.app.timers.register(tick, first_interval=1.0)
