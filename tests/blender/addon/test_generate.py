"""Generate with the real native module and the tiny model: a new action, keys per frame, correct pose,
earlier actions kept, cancel and errors leave the scene as it was."""
import json
import os
import subprocess

import bpy
import numpy as np
import pytest

import freetalker as ft
from conftest import BUILD, FAST, add_segment, needs_audio
from freetalker_blender.blender import compat, generate, sequencer_strips, timeline_sync
from freetalker_blender.core import axes


def make_scene(scene, speech_wav=None):
    bpy.ops.freetalker.add_rig()
    scene.frame_start = 1
    add_segment(scene, 1, 73, text="a person waves")                   # 3 s at 24 fps
    if speech_wav:
        add_segment(scene, 73, 145, audio=speech_wav, text="talks with both hands", gamma=0.5)
    else:
        add_segment(scene, 73, 145, text="walks forward")
    sequencer_strips.sync(scene)  # as the list operators leave it: the segments' strips in place
    return scene.freetalker.target


def scene_state(scene):
    """What a user could notice changed: actions, the rig's action, markers, strips and every setting."""
    settings = scene.freetalker
    strips = sorted(s.name for s in compat.all_strips(scene))
    rig = settings.target
    return {
        "actions": sorted((a.name, a.use_fake_user) for a in bpy.data.actions),
        "rig_action": rig.animation_data.action.name if rig and rig.animation_data and rig.animation_data.action else None,
        "markers": sorted((m.name, m.frame) for m in scene.timeline_markers),
        "strips": strips,
        "settings": {k: getattr(settings, k) for k in ("seed", "threads", "steps_preset", "custom_steps", "method",
                                                        "default_gamma", "last_report", "active_segment")},
        "segments": [(s.start_frame, s.end_frame, s.text, s.audio, s.gamma) for s in settings.segments],
        "modes": [pb.rotation_mode for pb in rig.pose.bones] if rig else [],
        "frames": (scene.frame_start, scene.frame_end, scene.frame_current),
    }


def test_generate_operator_writes_a_new_action_with_a_key_per_frame(fresh_scene):
    rig = make_scene(fresh_scene)
    assert bpy.ops.freetalker.generate() == {"FINISHED"}
    action = rig.animation_data.action
    assert action is not None and action.name.startswith("FreeTalker ")
    frames = 144  # [1, 145) at 24 fps
    assert tuple(action.frame_range) == (1.0, 144.0)
    curves = compat.action_fcurves(action, compat.current_slot(rig))
    assert len(curves) == 55 * 4 + 3
    assert all(len(c.keyframe_points) == frames for c in curves)
    locations = [c for c in curves if c.data_path == 'pose.bones["pelvis"].location']
    assert sorted(c.array_index for c in locations) == [0, 1, 2]
    assert len({c.group.name for c in curves}) == 55
    if compat.has_slotted_actions():  # 4.4+: the curves live in a channelbag for the rig's own slot
        assert [s.target_id_type for s in action.slots] == ["OBJECT"]
        assert rig.animation_data.action_slot == action.slots[0]
    else:
        assert action.id_root == "OBJECT" and len(action.fcurves) == len(curves)
    info = json.loads(action["freetalker"])
    assert info["steps"] == 4 and info["frames"] == frames and info["first_frame"] == 1
    assert "144 frames (6.0 s) at 24 fps, 4 steps DDIM" in fresh_scene.freetalker.last_report
    # The transition between the two segments is marked on the timeline.
    assert [m.name for m in fresh_scene.timeline_markers if m.name.startswith(timeline_sync.TRANSITION)] \
        == ["FT transition 1→2"]


def test_posed_rig_matches_the_generated_joints(fresh_scene):
    rig = make_scene(fresh_scene)
    request = generate.gather(fresh_scene, **FAST)
    result = generate.run(request)
    generate.apply(fresh_scene, request, result)
    expected = axes.vectors_to_blender(result["joints"])
    names = list(ft.smplx_skeleton().names)
    for t in (0, 40, 143):
        fresh_scene.frame_set(1 + t)
        heads = np.array([tuple(rig.matrix_world @ rig.pose.bones[n].head) for n in names])
        assert np.allclose(heads, expected[t], atol=2e-4), (t, np.abs(heads - expected[t]).max())


def test_any_armature_with_smplx_names_can_be_the_target(fresh_scene):
    """A rig whose bones all point along +Y with random rolls and Meshcapade eye names."""
    names = list(ft.smplx_skeleton().names)
    rest = axes.vectors_to_blender(np.asarray(ft.smplx_skeleton().rest))
    armature = bpy.data.armatures.new("Other")
    rig = bpy.data.objects.new("Other", armature)
    fresh_scene.collection.objects.link(rig)
    bpy.context.view_layer.objects.active = rig
    bpy.ops.object.mode_set(mode="EDIT")
    rng = np.random.default_rng(5)
    edit = []
    for j, name in enumerate(names):
        bone = armature.edit_bones.new({"left_eye_smplhf": "left_eye", "right_eye_smplhf": "right_eye"}.get(name, name))
        bone.head, bone.tail = tuple(rest[j]), tuple(rest[j] + [0.0, 0.05, 0.0])
        bone.roll = float(rng.uniform(-3, 3))
        parent = ft.smplx_skeleton().parents[j]
        bone.parent = edit[parent] if parent >= 0 else None
        edit.append(bone)
    bpy.ops.object.mode_set(mode="OBJECT")
    fresh_scene.freetalker.target = rig
    add_segment(fresh_scene, 1, 97, text="bows")
    request = generate.gather(fresh_scene, **FAST)
    result = generate.run(request)
    generate.apply(fresh_scene, request, result)
    fresh_scene.frame_set(50)
    heads = np.array([tuple(rig.pose.bones[b.name].head) for b in armature.bones])
    order = [names.index({"left_eye": "left_eye_smplhf", "right_eye": "right_eye_smplhf"}.get(b.name, b.name))
             for b in armature.bones]
    assert np.allclose(heads, axes.vectors_to_blender(result["joints"][49])[order], atol=2e-4)


def test_an_earlier_action_survives_with_a_fake_user(fresh_scene):
    rig = make_scene(fresh_scene)
    rig.pose.bones["head"].keyframe_insert("rotation_quaternion", frame=1)
    hand_keyed = rig.animation_data.action
    hand_keyed.name = "Hand keyed"
    assert bpy.ops.freetalker.generate() == {"FINISHED"}
    first = rig.animation_data.action
    assert bpy.ops.freetalker.generate() == {"FINISHED"}
    second = rig.animation_data.action
    assert len({hand_keyed.name, first.name, second.name}) == 3
    assert bpy.data.actions["Hand keyed"].use_fake_user and first.use_fake_user
    assert len(compat.action_fcurves(bpy.data.actions["Hand keyed"])) == 4  # untouched


def test_cancel_leaves_the_scene_exactly_as_it_was(fresh_scene, speech_wav):
    rig = make_scene(fresh_scene, speech_wav)
    rig.pose.bones["head"].keyframe_insert("rotation_quaternion", frame=1)
    fresh_scene.timeline_markers.new("mine", frame=5)
    before = scene_state(fresh_scene)
    cancel = ft.CancelFlag()
    seen = []

    def press_escape(stage, fraction):  # the user cancels as soon as the first progress arrives
        seen.append(stage)
        cancel.set()

    with pytest.raises(KeyboardInterrupt):
        generate.generate_now(fresh_scene, progress=press_escape, cancel=cancel, **FAST)
    assert seen and scene_state(fresh_scene) == before


def test_the_worker_thread_path_cancels_cleanly(fresh_scene):
    """What the modal operator does: run() on a GenerationJob thread, cancel from the main thread."""
    from freetalker_blender.core.generation_job import CANCELLED, GenerationJob
    make_scene(fresh_scene)
    before = scene_state(fresh_scene)
    request = generate.gather(fresh_scene, steps=400, method="ddpm", threads=1, model=FAST["model"])
    job = GenerationJob(lambda progress, cancel: generate.run(request, progress, cancel), ft.CancelFlag()).start()
    job.cancel()
    assert job.wait(60) and job.state == CANCELLED and job.result is None
    assert scene_state(fresh_scene) == before


def test_invalid_segments_are_reported_not_raised_as_tracebacks(fresh_scene, tmp_path):
    make_scene(fresh_scene)
    add_segment(fresh_scene, 100, 180, text="bows")                               # overlaps segment 2
    add_segment(fresh_scene, 200, 260, audio=str(tmp_path / "gone.wav"))          # missing file
    sequencer_strips.sync(fresh_scene)  # the strips show the list, as the list operators leave them
    before = scene_state(fresh_scene)
    with pytest.raises(RuntimeError) as raised:  # how bpy.ops surfaces an operator's ERROR report
        bpy.ops.freetalker.generate()
    message = str(raised.value)
    assert "segment 3: frames [100, 180) overlap segment 2 [73, 145)" in message
    assert 'segment 4: audio file "' in message and "gone.wav" in message
    assert "Traceback" not in message
    assert scene_state(fresh_scene) == before


def test_problems_show_unknown_words_before_generating(fresh_scene):
    make_scene(fresh_scene)
    fresh_scene.freetalker.segments[0].text = "a person zorblaxes"
    warnings = [str(p) for p in generate.problems(fresh_scene, FAST["model"]) if p.severity == "warning"]
    assert warnings == ["segment 1: the model has never seen: zorblaxes"]


def test_no_rig_is_a_readable_error(fresh_scene):
    add_segment(fresh_scene, 1, 97, text="waves")
    with pytest.raises(RuntimeError, match="no SMPL-X rig in the scene"):
        bpy.ops.freetalker.generate()
    assert not bpy.data.actions


def test_a_target_without_smplx_bones_is_refused_before_generating(fresh_scene):
    armature = bpy.data.armatures.new("Plain")
    plain = bpy.data.objects.new("Plain", armature)
    fresh_scene.collection.objects.link(plain)
    bpy.context.view_layer.objects.active = plain
    bpy.ops.object.mode_set(mode="EDIT")
    bone = armature.edit_bones.new("Bone")
    bone.head, bone.tail = (0, 0, 0), (0, 0, 1)
    bpy.ops.object.mode_set(mode="OBJECT")
    fresh_scene.freetalker.target = plain
    add_segment(fresh_scene, 1, 97, text="waves")
    with pytest.raises(RuntimeError, match=r'the rig "Plain" has no bones that a bone map knows \(Bone\): it needs '
                                           "SMPL-X bone names"):
        bpy.ops.freetalker.generate()
    assert not bpy.data.actions


def test_failure_while_applying_restores_the_scene(fresh_scene):
    rig = make_scene(fresh_scene)
    request = generate.gather(fresh_scene, **FAST)
    result = generate.run(request)
    before = scene_state(fresh_scene)
    broken = dict(result, report={"notes": [object()]})  # not JSON: fails after the new action exists
    with pytest.raises(generate.GenerationError, match='could not write the motion onto "SMPLX-neutral"'):
        generate.apply(fresh_scene, request, broken)
    assert scene_state(fresh_scene) == before and rig.animation_data is None


@needs_audio
def test_audio_segments_become_sound_strips(fresh_scene, speech_wav):
    make_scene(fresh_scene, speech_wav)
    fresh_scene.freetalker.segments[1].audio_offset = 0.5
    assert bpy.ops.freetalker.generate() == {"FINISHED"}
    strips = [s for s in sequencer_strips.our_strips(fresh_scene) if s.type == "SOUND"]
    assert len(strips) == 1
    assert strips[0].frame_final_start == 73 and strips[0].frame_final_end <= 145
    assert strips[0].frame_offset_start == 12  # 0.5 s at 24 fps: playback starts where the segment's speech does


def test_scene_fps_changed_while_generating_is_resampled(fresh_scene):
    rig = make_scene(fresh_scene)
    request = generate.gather(fresh_scene, **FAST)
    result = generate.run(request)
    fresh_scene.render.fps = 30  # the user changed the frame rate while the worker ran
    generate.apply(fresh_scene, request, result)
    action = rig.animation_data.action
    assert tuple(action.frame_range) == (1.0, 180.0)  # 6 s at 30 fps
    assert all(len(c.keyframe_points) == 180 for c in compat.action_fcurves(action, compat.current_slot(rig)))


def test_without_audio_the_strip_is_skipped_with_a_message(fresh_scene, speech_wav, monkeypatch):
    """What a Blender built without Audaspace does (PyPI's bpy 4.2 is one): motion yes, strips no, a warning."""
    monkeypatch.setattr(compat, "has_audio", lambda: False)
    make_scene(fresh_scene, speech_wav)
    warnings = []
    action = generate.generate_now(fresh_scene, warn=warnings.append, **FAST)
    assert action.frame_range[:] == pytest.approx((1.0, 144.0))
    assert not [s for s in compat.all_strips(fresh_scene) if s.type == "SOUND"]
    assert [w for w in warnings if "built without audio (Audaspace): no sound strip for segment 2" in w]


def test_generate_is_one_undo_step(fresh_scene):
    """Ctrl+Z after Generate takes the take off the rig and keeps the segment list (headless: ed.undo)."""
    make_scene(fresh_scene)
    bpy.ops.ed.undo_push(message="rig and segments")
    # A script's operator call pushes no undo step unless asked to (undo=True); the button always asks.
    assert bpy.ops.freetalker.generate("EXEC_DEFAULT", True) == {"FINISHED"}
    assert bpy.data.objects["SMPLX-neutral"].animation_data.action.name.startswith("FreeTalker ")
    assert bpy.ops.ed.undo() == {"FINISHED"}
    rig = bpy.data.objects["SMPLX-neutral"]  # undo replaced every data-block: look it up again
    assert rig.animation_data is None or rig.animation_data.action is None
    assert len(bpy.context.scene.freetalker.segments) == 2
    assert not [m for m in bpy.context.scene.timeline_markers if m.name.startswith(timeline_sync.TRANSITION)]
    assert bpy.ops.ed.redo() == {"FINISHED"}
    assert bpy.data.objects["SMPLX-neutral"].animation_data.action.name.startswith("FreeTalker ")


def test_failure_after_a_first_take_gives_the_rig_back_its_action_and_slot(fresh_scene):
    rig = make_scene(fresh_scene)
    first = generate.generate_now(fresh_scene, **FAST)
    first_slot = compat.current_slot(rig)
    request = generate.gather(fresh_scene, **FAST)
    result = generate.run(request)
    before = scene_state(fresh_scene)
    with pytest.raises(generate.GenerationError):
        generate.apply(fresh_scene, request, dict(result, report={"notes": [object()]}))
    assert scene_state(fresh_scene) == before
    assert compat.current_action(rig) == first and compat.current_slot(rig) == first_slot
    assert len(compat.action_fcurves(first, first_slot)) == 55 * 4 + 3


@pytest.fixture(scope="module")
def minilm_model(tmp_path_factory):
    """A tiny model trained for two steps with the pretrained minilm text encoder (it lists its captions)."""
    work = tmp_path_factory.mktemp("minilm")
    cli = os.path.join(BUILD, "bin", "freetalker")
    subprocess.run([cli, "synth", "--out", str(work / "data"), "--clips", "12", "--seed", "2", "--speech-fraction", "0"],
                   check=True, capture_output=True)
    subprocess.run([cli, "train", str(work / "data"), "--model", str(work / "m.ftm"), "--latent", "32", "--layers", "1",
                    "--heads", "2", "--ff", "64", "--frames", "120", "--batch", "2", "--steps", "2",
                    "--text-encoder", "minilm", "--threads", "1"], check=True, capture_output=True)
    return str(work / "m.ftm")


def test_the_panel_shows_the_training_captions_a_prompt_is_read_as(fresh_scene, minilm_model):
    near = generate.nearest_captions("The presenter PACES in a circle!", minilm_model, k=3)
    assert len(near) == 3 and near[0][1] >= near[1][1] >= near[2][1]
    assert near[0][0] == "the presenter paces in a circle" and near[0][1] > 0.95, near
    assert generate.nearest_captions("", minilm_model) == []
    # A model that lists no captions (the tiny random one) shows nothing and loads no engine for it.
    assert generate.nearest_captions("takes a bow", FAST["model"]) == []
