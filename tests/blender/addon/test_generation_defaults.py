"""The defaults a new scene generates with: Plant Feet (on: with the shipped model a walking rig's stance
foot stays where it stepped instead of gliding with the body; switched off, the take and its report say
so) and the γ of a new segment (the native timeline's default, ft.DEFAULT_GAMMA)."""
import json

import bpy
import numpy as np

from conftest import add_segment
from freetalker_blender.blender import generate

WALK = dict(steps=10, method="ddim", threads=1)  # the shipped model (the tiny random one jumps metres a frame)
FEET = ("left_foot", "right_foot")


def stance_slide(scene, rig, frames):
    """Per frame, how far the foot that moves least slides over the ground (m), median over the take."""
    ground = []
    for f in frames:
        scene.frame_set(f)
        ground.append([tuple(rig.matrix_world @ rig.pose.bones[b].head)[:2] for b in FEET])
    steps = np.linalg.norm(np.diff(np.array(ground), axis=0), axis=2)  # frames − 1 × feet
    return float(np.median(steps.min(axis=1)))


def test_plant_feet_holds_the_stance_foot_and_off_is_said(fresh_scene):
    bpy.ops.freetalker.add_rig()
    rig = fresh_scene.freetalker.target
    fresh_scene.frame_start = 1
    add_segment(fresh_scene, 1, 121, text="a person walks forward", gamma=2.5)  # 5 s at 24 fps
    settings = fresh_scene.freetalker
    assert settings.plant_feet
    planted = generate.generate_now(fresh_scene, **WALK)
    assert json.loads(planted["freetalker"])["foot_planting"] is True
    held = stance_slide(fresh_scene, rig, range(1, 121))
    settings.plant_feet = False
    loose = generate.generate_now(fresh_scene, **WALK)
    assert json.loads(loose["freetalker"])["foot_planting"] is False
    assert "feet not planted" in settings.last_report
    glide = stance_slide(fresh_scene, rig, range(1, 121))
    print(f"stance foot slides {1000 * held:.1f} mm a frame with Plant Feet, {1000 * glide:.1f} mm without")
    # The 32522-step default: 9.4 mm a frame without, 4.9 mm with (the 25522-step one glided more); the bar
    # is the Python lane's (tests/python/test_generate.py), where this prompt's seeds give 0.35–0.9×.
    assert held < 0.7 * glide


def test_new_segments_get_the_timelines_default_gamma(fresh_scene):
    """A segment added in the add-on gets the γ a JSON segment without one gets (ft.DEFAULT_GAMMA)."""
    import freetalker as ft
    settings = fresh_scene.freetalker
    assert settings.default_gamma == ft.DEFAULT_GAMMA == 2.5
    bpy.ops.freetalker.segment_add_range()
    assert settings.segments[-1].gamma == ft.DEFAULT_GAMMA
    assert settings.segments.add().gamma == ft.DEFAULT_GAMMA   # the property's own default too
