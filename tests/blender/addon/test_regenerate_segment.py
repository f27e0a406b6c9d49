"""Regenerate Segment (blender/takes.py, FREETALKER_OT_regenerate_segment): the selected segment is
sampled again with a new seed against the current take, as a new take whose keys outside the segment
and its 1-s transitions equal the earlier take's exactly."""
import bpy
import numpy as np
import pytest

from conftest import FAST, add_segment
from freetalker_blender.blender import compat, generate, ops_takes, takes


def talk(scene):
    bpy.ops.freetalker.add_rig()
    scene.frame_start = 1
    for first, text in ((1, "waves"), (97, "bows"), (193, "walks forward")):  # 4 s each at 24 fps
        add_segment(scene, first, first + 96, text=text)


def keys(action, rig):
    curves = compat.action_fcurves(action, compat.current_slot(rig))
    values = {}
    for c in curves:
        points = np.zeros(2 * len(c.keyframe_points))
        c.keyframe_points.foreach_get("co", points)
        values[(c.data_path, c.array_index)] = points[1::2]
    return values


def test_regenerating_a_segment_keeps_every_other_frame(fresh_scene):
    talk(fresh_scene)
    first = generate.generate_now(fresh_scene, **FAST)
    rig = fresh_scene.freetalker.target
    before = keys(first, rig)
    fresh_scene.freetalker.active_segment = 1
    assert bpy.ops.freetalker.regenerate_segment() == {"FINISHED"}
    second = rig.animation_data.action
    assert second != first and second.name.startswith("FreeTalker ")
    item = fresh_scene.freetalker.segments[1]
    assert item.use_seed and item.seed == fresh_scene.freetalker.seed + 1  # the new seed, in the UI
    assert "regenerated segment 2" in fresh_scene.freetalker.last_report
    span = takes.result_of(second)["report"]["regenerated"]["spans"][0]["frames"]  # output frames, half-open
    assert 40 <= span[0] < 96 and 194 <= span[1] <= 240, span
    after = keys(second, rig)
    assert all(np.array_equal(after[k][:span[0]], before[k][:span[0]]) for k in before)  # before: the same keys
    for path in {p for p, _ in before}:  # after: the same rotations; keys stay sign-continuous through the new
        rows = [k for k in before if k[0] == path]  # segment, so a bone's quaternion may come out negated
        new, old = (np.stack([d[k][span[1]:] for k in sorted(rows)]) for d in (after, before))
        assert np.array_equal(new, old) or (path.endswith("rotation_quaternion") and np.array_equal(new, -old)), path
    pelvis = ('pose.bones["pelvis"].rotation_quaternion', 1)
    assert not np.array_equal(after[pelvis][120:170], before[pelvis][120:170])  # the segment itself changed
    assert len(rig.animation_data.nla_tracks) == 2  # a new take beside the first


def test_without_a_take_of_this_session_it_says_what_to_do(fresh_scene):
    talk(fresh_scene)
    fresh_scene.freetalker.active_segment = 0
    assert not bpy.ops.freetalker.regenerate_segment.poll()
    with pytest.raises(generate.GenerationError, match="Generate the talk first"):
        generate.gather(fresh_scene, regenerate=0, **FAST)
    generate.generate_now(fresh_scene, **FAST)
    with pytest.raises(generate.GenerationError, match="segment 5 is not in the list"):
        generate.gather(fresh_scene, regenerate=4, **FAST)


def test_an_earlier_take_is_one_click_away(fresh_scene):
    talk(fresh_scene)
    first = generate.generate_now(fresh_scene, **FAST)
    fresh_scene.freetalker.active_segment = 2
    assert bpy.ops.freetalker.regenerate_segment() == {"FINISHED"}
    rig = fresh_scene.freetalker.target
    listed = ops_takes.rig_takes(rig)
    assert [a for a, _ in listed] == [rig.animation_data.action, first]  # newest first
    assert "segment 3 again" in listed[0][1] and "again" not in listed[1][1]
    assert bpy.ops.freetalker.use_take(action=first.name) == {"FINISHED"}
    assert rig.animation_data.action == first
    assert bpy.ops.freetalker.regenerate_segment.poll()  # the earlier take is this session's too
    with pytest.raises(RuntimeError, match="is not a take"):
        bpy.ops.freetalker.use_take(action="no such action")
