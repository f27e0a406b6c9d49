"""The segments as Sequencer strips, both ways (blender/sequencer_strips.py): written on save, the user's
moves, deletions, splits and duplicates read back, user strips untouched, overlaps reported, the
headless `--scene` run, and each take as an NLA track."""
import json
import shutil

import bpy
import pytest

from conftest import FAST, HAS_AUDIO, ROOT, TINY_MODEL, add_segment, run_blender
from freetalker_blender.blender import compat, generate, sequencer_strips, timeline_sync
from freetalker_blender.core import strip_sync

CLI = f"{ROOT}/addon/freetalker_blender/cli.py"
FAST_ARGS = ["--steps", "4", "--method", "ddim", "--threads", "1", "--model", TINY_MODEL]


def strips_of(scene, item, part=None):
    return [s for s in sequencer_strips.our_strips(scene) if s[sequencer_strips.UID_KEY] == item.uid
            and (part is None or s[sequencer_strips.PART_KEY] == part)]


def text_strip(scene, item):
    strip, = strips_of(scene, item, strip_sync.TEXT_PART)
    return strip


def three_segments(scene):
    add_segment(scene, 1, 49, text="waves")
    add_segment(scene, 49, 97, text="bows")
    add_segment(scene, 97, 145, text="walks forward")
    sequencer_strips.sync(scene)
    return scene.freetalker.segments


def user_strips(scene):
    """A colour strip and a text strip of the user's, on channels the add-on does not use."""
    collection = compat.strips(scene, create=True)
    mine = compat.new_effect_strip(collection, "my title", "TEXT", 2, 10, 60)
    mine.text = "My talk"
    compat.new_effect_strip(collection, "my backdrop", "COLOR", 3, 1, 200)
    return lambda: sorted((s.name, s.type, s.channel, s.frame_final_start, s.frame_final_end, s.mute)
                          for s in compat.all_strips(scene)
                          if not sequencer_strips.ours(s) and not timeline_sync.is_transition_strip(s))


@pytest.fixture
def talk(tmp_path, speech_wav):
    shutil.copy(speech_wav, tmp_path / "speech.wav")
    path = tmp_path / "talk.json"
    path.write_text(json.dumps({"fps": 12, "seed": 5, "segments": [
        {"start": 0.0, "end": 1.5, "text": "a person waves"},
        {"start": 1.5, "end": 3.0, "audio": "speech.wav", "gamma": 0.0},
        {"start": 3.0, "end": 4.5, "text": "bows"}]}))
    return path


def test_a_saved_blend_has_a_strip_per_segment_with_its_frames_and_prompt(talk, tmp_path):
    blend = tmp_path / "out.blend"
    done = run_blender(CLI, [talk, "--save", blend, *FAST_ARGS])
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    with sequencer_strips.paused():  # look at the file as saved
        bpy.ops.wm.open_mainfile(filepath=str(blend))
    scene = bpy.context.scene
    segments = scene.freetalker.segments
    assert len({s.uid for s in segments}) == 3 and all(s.uid for s in segments)
    for item, (start, end) in zip(segments, [(1, 19), (19, 37), (37, 55)]):
        strip, = strips_of(scene, item)
        assert (strip.frame_final_start, strip.frame_final_end) == (start, end) or strip.type == "SOUND"
        assert strip.channel >= sequencer_strips.CHANNELS[strip_sync.TEXT_PART]
    assert [text_strip(scene, segments[i]).text for i in (0, 2)] == ["a person waves", "bows"]
    audio, = strips_of(scene, segments[1], strip_sync.AUDIO_PART)
    assert audio.type == ("SOUND" if HAS_AUDIO else "COLOR") and audio.frame_final_start == 19
    assert not scene.render.use_sequencer  # renders still show the camera, not the muted strips


def test_a_strip_moved_in_a_saved_file_moves_its_segment_when_generated_with_scene(talk, tmp_path):
    first, moved, out = tmp_path / "first.blend", tmp_path / "moved.blend", tmp_path / "out.blend"
    done = run_blender(CLI, [talk, "--save", first, *FAST_ARGS])
    assert done.returncode == 0, done.stderr[-2000:]
    with sequencer_strips.paused():  # edit the strips only, as a user would, and save without syncing
        bpy.ops.wm.open_mainfile(filepath=str(first))
        scene = bpy.context.scene
        text_strip(scene, scene.freetalker.segments[2]).frame_start += 10
        bpy.ops.wm.save_as_mainfile(filepath=str(moved))
        assert scene.freetalker.segments[2].start_frame == 37  # the list in the file is stale
    done = run_blender(CLI, ["--scene", "--open", moved, "--save", out, *FAST_ARGS])
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert "3 segment(s) from the scene's Sequencer strips" in done.stdout
    bpy.ops.wm.open_mainfile(filepath=str(out))
    scene = bpy.context.scene
    assert [(s.start_frame, s.end_frame) for s in scene.freetalker.segments] == [(1, 19), (19, 37), (47, 65)]
    assert scene.freetalker.target.animation_data.action.frame_range[:] == pytest.approx((1.0, 64.0))


def test_scene_without_a_blend_or_with_a_timeline_too_is_refused(talk):
    done = run_blender(CLI, ["--scene", *FAST_ARGS])
    assert done.returncode == 1 and "--scene needs a .blend" in done.stderr
    done = run_blender(CLI, [talk, "--scene", *FAST_ARGS])
    assert done.returncode == 2 and "not both or neither" in done.stderr


def test_user_strips_on_other_channels_survive_every_sync(fresh_scene):
    theirs = user_strips(fresh_scene)
    before = theirs()
    segments = three_segments(fresh_scene)
    text_strip(fresh_scene, segments[1]).frame_start += 5
    sequencer_strips.sync(fresh_scene)
    compat.strips(fresh_scene).remove(text_strip(fresh_scene, segments[0]))
    sequencer_strips.sync(fresh_scene)
    segments[0].text = ""  # idle now: its text strip becomes a colour strip
    sequencer_strips.sync(fresh_scene)
    assert theirs() == before


def test_deleting_a_strip_deletes_its_segment(fresh_scene):
    segments = three_segments(fresh_scene)
    compat.strips(fresh_scene).remove(text_strip(fresh_scene, segments[1]))
    sequencer_strips.sync(fresh_scene)
    assert [s.text for s in segments] == ["waves", "walks forward"]
    assert len(sequencer_strips.our_strips(fresh_scene)) == 2


def test_an_overlap_made_by_moving_a_strip_is_reported(fresh_scene):
    segments = three_segments(fresh_scene)
    text_strip(fresh_scene, segments[1]).frame_start -= 20  # Blender shuffles it to a free channel
    sequencer_strips.sync(fresh_scene)
    assert (segments[1].start_frame, segments[1].end_frame) == (29, 77)
    errors = [str(p) for p in generate.problems(fresh_scene) if p.severity == "error"]
    assert "segment 2: frames [29, 77) overlap segment 1 [1, 49)" in errors


def test_a_split_strip_becomes_two_segments(fresh_scene):
    segments = three_segments(fresh_scene)
    segments[0].gamma = 0.5
    text_strip(fresh_scene, segments[0]).split(frame=25, split_method="SOFT")
    sequencer_strips.sync(fresh_scene)
    assert [(s.start_frame, s.end_frame, s.text, s.gamma) for s in segments][:2] == [(1, 25, "waves", 0.5),
                                                                                    (25, 49, "waves", 0.5)]
    assert len({s.uid for s in segments}) == 4
    assert all(len(strips_of(fresh_scene, s)) == 1 for s in segments)


def test_editing_the_list_moves_the_strips_through_the_handler(fresh_scene):
    segments = three_segments(fresh_scene)
    segments[2].start_frame, segments[2].end_frame = 150, 200
    segments[2].text = "takes a bow"
    bpy.context.view_layer.update()  # a depsgraph update: the handler's cheap check sees the list changed
    strip = text_strip(fresh_scene, segments[2])
    assert (strip.frame_final_start, strip.frame_final_end, strip.text) == (150, 200, "takes a bow")
    strip.frame_start += 10  # ... and a strip moved in the Sequencer changes the list
    bpy.context.view_layer.update()
    assert (segments[2].start_frame, segments[2].end_frame) == (160, 210)


def test_each_take_is_an_nla_track_and_the_newest_stays_the_active_action(fresh_scene):
    bpy.ops.freetalker.add_rig()
    fresh_scene.frame_start = 1
    three_segments(fresh_scene)
    first = generate.generate_now(fresh_scene, **FAST)
    second = generate.generate_now(fresh_scene, **dict(FAST, seed=3))
    rig = fresh_scene.freetalker.target
    tracks = rig.animation_data.nla_tracks
    assert [t.name for t in tracks] == [first.name, second.name] and all(t.mute for t in tracks)
    assert [[s.action for s in t.strips] for t in tracks] == [[first], [second]]
    assert all(t.strips[0].frame_start == 1 for t in tracks)
    assert rig.animation_data.action == second


def test_transitions_are_marked_regions_around_the_segment_boundaries(fresh_scene):
    bpy.ops.freetalker.add_rig()
    fresh_scene.frame_start = 1
    for first in (1, 97, 193):  # 4 s each at 24 fps: long enough for a clip of its own (2 s would be merged)
        add_segment(fresh_scene, first, first + 96, text=("waves", "bows", "walks forward")[first // 96])
    users = user_strips(fresh_scene)
    before = users()
    generate.generate_now(fresh_scene, **FAST)
    generate.generate_now(fresh_scene, **dict(FAST, seed=3))  # re-marking replaces the regions
    regions = sorted(timeline_sync.transition_strips(fresh_scene), key=lambda s: s.frame_final_start)
    assert [(s.name, s.type, s.channel, s.mute) for s in regions] == [
        ("FT transition 1→2", "COLOR", 32, True), ("FT transition 2→3", "COLOR", 32, True)]
    for strip, boundary in zip(regions, (97, 193)):  # DoubleTake blends 1 s to 2 s around each boundary
        start, end = strip.frame_final_start, strip.frame_final_end
        assert start <= boundary <= end and 30 <= end - start <= 50, (strip.name, start, end)
    info = json.loads(fresh_scene.freetalker.target.animation_data.action["freetalker"])
    assert info["transitions"] == [[s.frame_final_start, s.frame_final_end] for s in regions]
    markers = sorted((m.frame, m.name) for m in fresh_scene.timeline_markers)
    assert markers == [(s.frame_final_start, s.name) for s in regions]
    sequencer_strips.sync(fresh_scene)  # the regions are not read back as segments
    assert len(fresh_scene.freetalker.segments) == 3 and len(timeline_sync.transition_strips(fresh_scene)) == 2
    assert users() == before
