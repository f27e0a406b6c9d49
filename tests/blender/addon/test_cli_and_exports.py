"""The headless CLI (separate Blender processes, `blender -b -P cli.py` or `python cli.py` under the bpy
module), its timeline loading, and the BVH/npz/FBX exports."""
import json
import os
import re
import shutil

import bpy
import numpy as np
import pytest

import freetalker as ft
from conftest import FAST, HAS_AUDIO, ROOT, TINY_MODEL, add_segment, needs_executable, run_blender
from freetalker_blender.blender import cli, compat, exports, generate, sequencer_strips

CLI = os.path.join(ROOT, "addon", "freetalker_blender", "cli.py")
FAST_ARGS = ["--steps", "4", "--method", "ddim", "--threads", "1", "--model", TINY_MODEL]
NO_AUDIO_NOTE = "built without audio (Audaspace)"


def patch_bvh_importer_open():
    """Debian's Blender 3.4 BVH importer opens files with mode 'rU', which Python 3.11 rejects."""
    import builtins
    from io_anim_bvh import import_bvh

    def open_without_universal_newlines(file, mode="r", *args, **kwargs):
        return builtins.open(file, mode.replace("U", "") or "r", *args, **kwargs)
    import_bvh.open = open_without_universal_newlines


@pytest.fixture
def talk(tmp_path, speech_wav):
    shutil.copy(speech_wav, tmp_path / "speech.wav")
    timeline = {"fps": 12, "seed": 5, "segments": [
        {"start": 0.0, "end": 1.5, "text": "a person waves"},
        {"start": 1.5, "end": 3.0, "audio": "speech.wav", "gamma": 0.0}]}
    path = tmp_path / "talk.json"
    path.write_text(json.dumps(timeline))
    return path


def ft_strips(scene):
    """The add-on's sound strips (the speech)."""
    return [s for s in sequencer_strips.our_strips(scene) if s.type == "SOUND"]


def test_cli_gestures_as_trained_runs_plain_speech_and_the_take_says_so(talk, tmp_path):
    blend = tmp_path / "out.blend"
    done = run_blender(CLI, [talk, "--save", blend, "--gestures", "as_trained", *FAST_ARGS])
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert "speech guidance" not in done.stdout
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    scene = bpy.context.scene
    assert scene.freetalker.gestures == "AS_TRAINED"   # saved with the scene
    info = json.loads(scene.freetalker.target.animation_data.action["freetalker"])
    assert (info["speech_guidance"], info["speech_smoothing"], info["smoothing"]) == (1.0, 0.0, 0.0)
    bad = run_blender(CLI, [talk, "--gestures", "wild", *FAST_ARGS])
    assert bad.returncode != 0 and "invalid choice: 'WILD'" in bad.stderr


def test_cli_renders_a_workbench_frame_saves_and_exports(talk, tmp_path):
    png, blend, bvh = tmp_path / "frame.png", tmp_path / "out.blend", tmp_path / "out.bvh"
    done = run_blender(CLI, [talk, "--save", blend, "--render", png, "--engine", "WORKBENCH", "--resolution",
                             "160x90", "--bvh", bvh, *FAST_ARGS])
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert "FreeTalker: added the rig SMPLX-neutral" in done.stdout
    image = bpy.data.images.load(str(png))
    assert tuple(image.size) == (160, 90)
    pixels = np.array(image.pixels[:]).reshape(90, 160, 4)
    assert pixels[..., :3].std() > 0.02  # a figure on a floor, not a blank frame
    bpy.ops.wm.open_mainfile(filepath=str(blend))
    scene = bpy.context.scene
    rig = scene.freetalker.target
    assert [s.text for s in scene.freetalker.segments] == ["a person waves", ""]
    assert rig.animation_data.action.frame_range[:] == pytest.approx((1.0, 36.0))  # 3 s at 12 fps
    if HAS_AUDIO:
        assert [s.frame_final_start for s in ft_strips(scene)] == [19]
    else:  # the add-on skips the strip, says so, and still generates from the speech
        assert ft_strips(scene) == [] and NO_AUDIO_NOTE in done.stdout
    before = {o.name for o in bpy.data.objects}
    patch_bvh_importer_open()
    assert bpy.ops.import_anim.bvh(filepath=str(bvh)) == {"FINISHED"}
    imported = [o for o in bpy.data.objects if o.name not in before and o.type == "ARMATURE"]
    assert len(imported) == 1 and len(imported[0].data.bones) == 55
    assert imported[0].animation_data.action.frame_range[1] - imported[0].animation_data.action.frame_range[0] == 35


BY_POSITION = pytest.param("blender -b scene.blend", marks=needs_executable("to open a .blend given by position"))


@pytest.mark.parametrize("how", ["--open", BY_POSITION])
def test_cli_on_a_saved_scene_reuses_its_rig_and_keeps_the_earlier_take(talk, tmp_path, how):
    first, second = tmp_path / "first.blend", tmp_path / "second.blend"
    done = run_blender(CLI, [talk, "--save", first, *FAST_ARGS])
    assert done.returncode == 0, done.stderr[-2000:]
    again = [talk, "--save", second, "--seed", "9", *FAST_ARGS]
    if how == "--open":
        done = run_blender(CLI, ["--open", first, *again])
    else:
        done = run_blender(CLI, again, blend=first)
    assert done.returncode == 0, done.stderr[-2000:]
    assert "added the rig" not in done.stdout and "seed 9" in done.stdout
    bpy.ops.wm.open_mainfile(filepath=str(second))
    assert [o.name for o in bpy.data.objects if o.type == "ARMATURE"] == ["SMPLX-neutral"]
    takes = [a for a in bpy.data.actions if a.name.startswith("FreeTalker ")]
    current = bpy.data.objects["SMPLX-neutral"].animation_data.action
    assert len(takes) == 2 and current in takes
    assert [a.use_fake_user for a in takes if a != current] == [True]  # the first take is kept
    assert len(ft_strips(bpy.context.scene)) == (1 if HAS_AUDIO else 0)


def test_cli_timeline_in_seconds_without_fps_lands_on_the_scene_frames(fresh_scene, tmp_path):
    """A 24-fps scene and a timeline in seconds with no fps: 1.5 s is frame 36 after the start, not 45."""
    fresh_scene.frame_start = 1
    scene_file = tmp_path / "scene24.blend"
    bpy.ops.wm.save_as_mainfile(filepath=str(scene_file))
    timeline = tmp_path / "seconds.json"
    timeline.write_text(json.dumps({"segments": [{"start": 0.0, "end": 1.5, "text": "a person waves"},
                                                 {"start": 1.5, "end": 4.0, "text": "bows"}]}))
    out = tmp_path / "out.blend"
    done = run_blender(CLI, [timeline, "--open", scene_file, "--save", out, *FAST_ARGS])
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert "scene frame rate set" not in done.stdout
    bpy.ops.wm.open_mainfile(filepath=str(out))
    scene = bpy.context.scene
    assert compat.scene_fps(scene) == 24.0
    assert [(s.start_frame, s.end_frame) for s in scene.freetalker.segments] == [(1, 37), (37, 97)]
    assert scene.freetalker.target.animation_data.action.frame_range[:] == pytest.approx((1.0, 96.0))
    assert [s.frame_final_start for s in sequencer_strips.our_strips(scene) if s.name.startswith("FT 2")] == [37]


def test_the_timeline_is_read_by_the_native_loader(tmp_path):
    """Frames without fps are scene frames; unknown keys and mixed units are errors naming the file and segment."""
    path = tmp_path / "t.json"
    path.write_text(json.dumps({"seed": 3, "segments": [{"start_frame": 0, "end_frame": 48, "text": "bows"},
                                                        {"start": 2.0, "end": 4.0, "gamma": 0.5}]}))
    loaded = cli.read_timeline(str(path), 24.0)
    assert loaded["fps"] == 24.0 and loaded["seed"] == 3
    assert [(s["start"], s["end"]) for s in loaded["segments"]] == [(0.0, 2.0), (2.0, 4.0)]
    for segment, problem in (({"start": 0, "end": 4, "txt": "typo"}, "segment 1: unknown key 'txt'"),
                             ({"start": 0, "end_frame": 4}, "segment 1: give 'start'/'end' (seconds)")):
        path.write_text(json.dumps({"fps": 30, "segments": [segment]}))
        with pytest.raises(cli.CliError, match=re.escape(f"{path}: ") + ".*" + re.escape(problem)):
            cli.read_timeline(str(path), 24.0)


def test_cli_movie_has_the_speech_muxed_in(talk, tmp_path):
    movie = tmp_path / "preview.mp4"
    done = run_blender(CLI, [talk, "--render", movie, "--resolution", "96x54", *FAST_ARGS])
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    data = movie.read_bytes()
    assert len(data) > 1000 and b"avc1" in data  # H.264 video ...
    if HAS_AUDIO:
        assert b"mp4a" in data  # ... and an AAC audio track
    else:
        assert b"mp4a" not in data and "the movie has no sound" in done.stdout


def test_cli_failures_exit_non_zero_with_one_readable_line(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"fps": 24, "segments": [{"start": 0, "end": 4, "audio": "nowhere.wav"}]}))
    done = run_blender(CLI, [bad, *FAST_ARGS])
    assert done.returncode == 1
    assert f'freetalker: error: {bad}: segment 1: audio file "nowhere.wav" not found' in done.stderr
    assert "Traceback" not in done.stderr + done.stdout
    done = run_blender(CLI, [tmp_path / "absent.json"])
    assert done.returncode == 1 and "absent.json: cannot open the timeline file" in done.stderr
    done = run_blender(CLI, [bad, "--engine", "POVRAY"])
    assert done.returncode == 2
    done = run_blender(CLI, [bad, "--open", tmp_path / "absent.blend"])
    assert done.returncode == 1 and "--open " in done.stderr and "absent.blend: no such .blend file" in done.stderr
    huge = tmp_path / "huge_seed.json"
    huge.write_text(json.dumps({"fps": 24, "seed": 2 ** 40, "segments": [{"start": 0, "end": 4, "text": "bows"}]}))
    done = run_blender(CLI, [huge])
    assert done.returncode == 1 and "the timeline: seed 1099511627776 must be an integer in [0, 2147483647]" in \
        done.stderr


def generated_rig(scene):
    bpy.ops.freetalker.add_rig()
    add_segment(scene, 1, 73, text="a person waves")
    add_segment(scene, 73, 121, text="bows")
    request = generate.gather(scene, **FAST)
    result = generate.run(request)
    generate.apply(scene, request, result)
    return scene.freetalker.target, result


def test_bvh_export_reads_back_as_the_generated_motion(fresh_scene, tmp_path):
    rig, result = generated_rig(fresh_scene)
    path = str(tmp_path / "take.bvh")
    assert bpy.ops.freetalker.export_bvh(filepath=path) == {"FINISHED"}
    clip = ft.smplx_clip_from_bvh(ft.read_bvh(path), ft.smplx_skeleton())
    assert clip.frames == 120 and abs(clip.fps - 24) < 1e-6
    # Same world joints as the generation (the BVH stores Euler angles at 6 decimals).
    assert np.allclose(ft.fk(clip), result["joints"], atol=1e-3)


def test_npz_and_fbx_exports(fresh_scene, tmp_path):
    rig, result = generated_rig(fresh_scene)
    npz = str(tmp_path / "take.npz")
    assert bpy.ops.freetalker.export_npz(filepath=npz) == {"FINISHED"}
    data = np.load(npz)
    assert data["poses"].shape == (120, 165) and data["trans"].shape == (120, 3)
    assert float(data["mocap_frame_rate"]) == 24 and data["betas"].shape == (10,)
    assert np.allclose(data["trans"], result["translation"], atol=1e-5)
    fbx = str(tmp_path / "take.fbx")
    assert bpy.ops.freetalker.export_fbx(filepath=fbx) == {"FINISHED"}
    before = {o.name for o in bpy.data.objects}
    assert bpy.ops.import_scene.fbx(filepath=fbx) == {"FINISHED"}
    imported = [o for o in bpy.data.objects if o.name not in before and o.type == "ARMATURE"]
    assert len(imported) == 1 and len(imported[0].data.bones) == 56


def test_export_without_motion_is_a_readable_error(fresh_scene, tmp_path):
    bpy.ops.freetalker.add_rig()
    with pytest.raises(RuntimeError, match="has no action to export: generate a motion first"):
        bpy.ops.freetalker.export_bvh(filepath=str(tmp_path / "x.bvh"))
    with pytest.raises(exports.ExportError, match="unknown export format"):
        exports.export(fresh_scene.freetalker.target, str(tmp_path / "x.obj"))


def test_a_failing_export_from_the_ui_leaves_no_partial_file(fresh_scene, tmp_path, monkeypatch):
    rig, _ = generated_rig(fresh_scene)
    target = tmp_path / "take.fbx"
    target.write_bytes(b"the earlier export")

    def half_written(rig, path):
        with open(path, "wb") as f:
            f.write(b"half an FBX")
        raise exports.ExportError("the exporter failed (simulated)")
    monkeypatch.setitem(exports.EXPORTERS, ".fbx", half_written)
    with pytest.raises(exports.ExportError, match="simulated"):
        exports.export(rig, str(target))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["take.fbx"] and target.read_bytes() == b"the earlier export"
    with pytest.raises(exports.ExportError, match="the folder .*missing does not exist"):
        exports.export(rig, str(tmp_path / "missing" / "take.bvh"))
    exports.export(rig, str(tmp_path / "take.bvh"))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["take.bvh", "take.fbx"]


def test_a_model_path_that_is_a_folder_says_so(fresh_scene, tmp_path):
    bpy.ops.freetalker.add_rig()
    add_segment(fresh_scene, 1, 49, text="waves")
    with pytest.raises(generate.GenerationError, match="is a folder, not a .ftm model"):
        generate.gather(fresh_scene, model=str(tmp_path))


def test_render_settings_exist_in_this_blender(fresh_scene):
    """The engine ids (BLENDER_EEVEE_NEXT in 4.2–4.x) and output formats (5.0: media types) the CLI sets."""
    render = fresh_scene.render
    for name in cli.ENGINES:
        render.engine = compat.render_engine_id(name)  # TypeError for an id this Blender does not have
        assert render.engine == compat.render_engine_id(name)
    image_settings = fresh_scene.render.image_settings
    for file_format in ("FFMPEG", *cli.IMAGE_FORMATS.values()):
        compat.set_file_format(image_settings, file_format)
        assert image_settings.file_format == file_format
