"""Headless CLI (separate Blender processes), exports, and the zip install."""
import json
import os
import shutil

import bpy
import numpy as np
import pytest

import freetalker as ft
from conftest import FAST, ROOT, TINY_MODEL, add_segment, run_blender
from freetalker_blender.blender import exports, generate

CLI = os.path.join(ROOT, "addon", "freetalker_blender", "cli.py")
FAST_ARGS = ["--steps", "4", "--method", "ddim", "--threads", "1", "--model", TINY_MODEL]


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


def test_cli_renders_a_workbench_frame_saves_and_exports(talk, tmp_path):
    png, blend, bvh = tmp_path / "frame.png", tmp_path / "out.blend", tmp_path / "out.bvh"
    done = run_blender(["-P", CLI, "--", str(talk), "--save", str(blend), "--render", str(png), "--engine",
                        "WORKBENCH", "--resolution", "160x90", "--bvh", str(bvh), *FAST_ARGS])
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
    assert [s.frame_final_start for s in scene.sequence_editor.sequences_all] == [19]
    before = {o.name for o in bpy.data.objects}
    patch_bvh_importer_open()
    assert bpy.ops.import_anim.bvh(filepath=str(bvh)) == {"FINISHED"}
    imported = [o for o in bpy.data.objects if o.name not in before and o.type == "ARMATURE"]
    assert len(imported) == 1 and len(imported[0].data.bones) == 55
    assert imported[0].animation_data.action.frame_range[1] - imported[0].animation_data.action.frame_range[0] == 35


def test_cli_on_a_saved_scene_reuses_its_rig_and_keeps_the_earlier_take(talk, tmp_path):
    first, second = tmp_path / "first.blend", tmp_path / "second.blend"
    done = run_blender(["-P", CLI, "--", str(talk), "--save", str(first), *FAST_ARGS])
    assert done.returncode == 0, done.stderr[-2000:]
    done = run_blender([str(first), "-P", CLI, "--", str(talk), "--save", str(second), "--seed", "9", *FAST_ARGS])
    assert done.returncode == 0, done.stderr[-2000:]
    assert "added the rig" not in done.stdout and "seed 9" in done.stdout
    bpy.ops.wm.open_mainfile(filepath=str(second))
    assert [o.name for o in bpy.data.objects if o.type == "ARMATURE"] == ["SMPLX-neutral"]
    takes = [a for a in bpy.data.actions if a.name.startswith("FreeTalker ")]
    current = bpy.data.objects["SMPLX-neutral"].animation_data.action
    assert len(takes) == 2 and current in takes
    assert [a.use_fake_user for a in takes if a != current] == [True]  # the first take is kept
    assert len([s for s in bpy.context.scene.sequence_editor.sequences_all if s.name.startswith("FT ")]) == 1


def test_cli_movie_has_the_speech_muxed_in(talk, tmp_path):
    movie = tmp_path / "preview.mp4"
    done = run_blender(["-P", CLI, "--", str(talk), "--render", str(movie), "--resolution", "96x54", *FAST_ARGS])
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    data = movie.read_bytes()
    assert len(data) > 1000 and b"avc1" in data and b"mp4a" in data  # H.264 video and an AAC audio track


def test_cli_failures_exit_non_zero_with_one_readable_line(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"fps": 24, "segments": [{"start": 0, "end": 4, "audio": "nowhere.wav"}]}))
    done = run_blender(["-P", CLI, "--", str(bad), *FAST_ARGS])
    assert done.returncode == 1
    assert 'freetalker: error: segment 1: audio file "' in done.stderr and "nowhere.wav" in done.stderr
    assert "Traceback" not in done.stderr + done.stdout
    done = run_blender(["-P", CLI, "--", str(tmp_path / "absent.json")])
    assert done.returncode == 1 and "absent.json: cannot open the timeline file" in done.stderr
    done = run_blender(["-P", CLI, "--", str(bad), "--engine", "POVRAY"])
    assert done.returncode == 2
    huge = tmp_path / "huge_seed.json"
    huge.write_text(json.dumps({"fps": 24, "seed": 2 ** 40, "segments": [{"start": 0, "end": 4, "text": "bows"}]}))
    done = run_blender(["-P", CLI, "--", str(huge)])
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


INSTALLED_CHECK = r'''
import os, sys, bpy, addon_utils
bpy.ops.preferences.addon_install(filepath=sys.argv[-1])
addon_utils.enable("freetalker_blender", default_set=True)
scene = bpy.context.scene
bpy.ops.freetalker.add_rig()
s = scene.freetalker.segments.add(); s.start_frame, s.end_frame, s.text = 1, 49, "a person waves"
scene.freetalker.steps_preset, scene.freetalker.custom_steps, scene.freetalker.threads = "CUSTOM", 2, 1
assert bpy.ops.freetalker.generate() == {"FINISHED"}
import freetalker
print("NATIVE", freetalker.__file__)
print("ASSETS", os.environ.get("FREETALKER_ASSETS"))
print("FRAMES", scene.freetalker.target.animation_data.action.frame_range[:])
'''


def test_the_zip_installs_and_generates_with_its_bundled_native_module(tmp_path):
    import subprocess
    import sys
    zip_path = tmp_path / "freetalker_blender.zip"
    built = subprocess.run([sys.executable, os.path.join(ROOT, "tools", "build_addon_zip.py"), "--out",
                            str(zip_path)], capture_output=True, text=True)
    assert built.returncode == 0, built.stderr
    script = tmp_path / "installed.py"
    script.write_text(INSTALLED_CHECK)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "FREETALKER_ASSETS", "FREETALKER_PYTHON")}
    env["BLENDER_USER_SCRIPTS"] = str(tmp_path / "scripts")
    done = subprocess.run([bpy.app.binary_path, "-b", "--factory-startup", "--python-exit-code", "1", "-P",
                           str(script), "--", str(zip_path)], capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    installed = str(tmp_path / "scripts" / "addons" / "freetalker_blender" / "vendor")
    assert f"NATIVE {installed}/freetalker/__init__.py" in done.stdout
    assert f"ASSETS {installed}/assets" in done.stdout
    assert "FRAMES (1.0, 48.0)" in done.stdout


def test_a_symlinked_dev_install_uses_the_repository_build(tmp_path):
    import subprocess
    addons = tmp_path / "scripts" / "addons"
    addons.mkdir(parents=True)
    (addons / "freetalker_blender").symlink_to(os.path.join(ROOT, "addon", "freetalker_blender"))
    script = tmp_path / "symlinked.py"
    script.write_text(INSTALLED_CHECK.replace("bpy.ops.preferences.addon_install(filepath=sys.argv[-1])\n", ""))
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "FREETALKER_ASSETS", "FREETALKER_PYTHON")}
    env["BLENDER_USER_SCRIPTS"] = str(tmp_path / "scripts")
    done = subprocess.run([bpy.app.binary_path, "-b", "--factory-startup", "--python-exit-code", "1", "-P",
                           str(script)], capture_output=True, text=True, env=env, timeout=300)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    build = os.environ.get("FT_BUILD_DIR", os.path.join(ROOT, "build"))
    assert f"NATIVE {os.path.join(build, 'python', 'freetalker', '__init__.py')}" in done.stdout
    assert "ASSETS None" in done.stdout and "FRAMES (1.0, 48.0)" in done.stdout
