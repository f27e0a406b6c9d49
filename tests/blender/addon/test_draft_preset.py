"""The Steps presets in a real Blender: Draft runs a distilled model at the setting its card names (the
tiny model with a student's card, as `freetalker train --distill-from` writes it), the take records it,
a model that is not distilled runs the draft setting its card names (the bundled default: 10 DDIM steps at
η 0.8), else 50 steps of the chosen sampler; Final is 1000 steps."""
import json
import os
import sys

import bpy

from conftest import ROOT, TINY_MODEL, add_segment
from freetalker_blender.blender import generate

sys.path.insert(0, os.path.join(ROOT, "tests", "addon_core"))
from model_cards import student_card, tiny_model_with_distillation  # noqa: E402


def test_draft_runs_a_distilled_model_at_its_own_setting(fresh_scene, tmp_path):
    bpy.ops.freetalker.add_rig()
    fresh_scene.frame_start = 1
    add_segment(fresh_scene, 1, 49, text="a person waves")   # 2 s at 24 fps
    settings = fresh_scene.freetalker
    settings.steps_preset, settings.method = "DRAFT", "DDPM"   # the sampler setting does not apply to it
    card = student_card("tiny-random.ftm", steps=3)
    card["sampling"]["smoothing"] = 0.6   # as tools/distill_draft_model.sh records it
    student = tiny_model_with_distillation(tmp_path / "student.ftm", card)

    request = generate.gather(fresh_scene, model=student)
    assert (request.model, request.steps, request.method, request.smoothing) == (student, 3, "ddim", 0.6)
    action = generate.generate_now(fresh_scene, model=student, threads=1)
    info = json.loads(action["freetalker"])   # what the take records about how it was made
    assert (info["steps"], info["method"], info["smoothing"]) == (3, "ddim", 0.6)
    assert not any("distilled" in note for note in info["notes"]), info["notes"]  # it ran at its own setting

    # Asked for other steps (the headless CLI's --steps), it runs them and the report says so.
    action = generate.generate_now(fresh_scene, model=student, steps=5, threads=1)
    notes = json.loads(action["freetalker"])["notes"]
    assert any("distilled for 3 ddim steps with smoothing 0.6" in note for note in notes), notes

    mine = generate.gather(fresh_scene, model=TINY_MODEL)   # not distilled: 50 steps of the chosen sampler
    assert (mine.model, mine.steps, mine.method) == (TINY_MODEL, 50, "ddpm")
    settings.steps_preset = "FINAL"
    final = generate.gather(fresh_scene, model=student)
    assert (final.steps, final.method) == (1000, "ddpm")
    settings.steps_preset = "DRAFT"   # the bundled default: its card's measured draft setting (docs/PERFORMANCE.md)
    default = generate.gather(fresh_scene)
    assert (os.path.basename(default.model), default.steps, default.method, default.eta, default.smoothing) == \
        ("default.ftm", 10, "ddim", 0.8, 0.0)
    action = generate.generate_now(fresh_scene, threads=1)
    assert (json.loads(action["freetalker"])["steps"], json.loads(action["freetalker"])["eta"]) == (10, 0.8)
    assert "10 steps DDIM η 0.8" in settings.last_report


def test_gestures_lively_by_default_as_trained_plain_and_the_take_says_which(fresh_scene, tmp_path):
    bpy.ops.freetalker.add_rig()
    fresh_scene.frame_start = 1
    add_segment(fresh_scene, 1, 49, text="a person waves")
    settings = fresh_scene.freetalker
    assert settings.gestures == "LIVELY"   # the engine's own default (core/gesture_styles.py)
    settings.steps_preset = "DRAFT"
    card = student_card("tiny-random.ftm", steps=3)
    card["sampling"]["smoothing"] = 0.6   # a draft model's whole-motion smoothing runs beside Lively's
    student = tiny_model_with_distillation(tmp_path / "student.ftm", card)
    lively = generate.gather(fresh_scene, model=student)
    assert (lively.speech_guidance, lively.speech_smoothing, lively.smoothing) == (3.0, 1.6, 0.6)
    action = generate.generate_now(fresh_scene, model=student, threads=1)
    info = json.loads(action["freetalker"])
    assert (info["speech_guidance"], info["speech_smoothing"], info["smoothing"]) == (3.0, 1.6, 0.6)
    assert "speech guidance 3, speech smoothing 1.6" in settings.last_report
    settings.gestures = "AS_TRAINED"
    plain = generate.gather(fresh_scene, model=TINY_MODEL)
    assert (plain.speech_guidance, plain.speech_smoothing, plain.smoothing) == (1.0, 0.0, 0.0)
    generate.generate_now(fresh_scene, model=TINY_MODEL, threads=1)
    assert "speech guidance" not in settings.last_report and "speech smoothing" not in settings.last_report
