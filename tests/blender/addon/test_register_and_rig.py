"""Registration cycles, the SMPL-X rig and the segment list's storage in the .blend."""
import os

import bpy
import numpy as np

import freetalker as ft
from conftest import ROOT, add_segment, needs_audio
from freetalker_blender.blender import compat, props, sequencer_strips
from freetalker_blender.core import axes

OPERATORS = ("FREETALKER_OT_generate", "FREETALKER_OT_add_rig", "FREETALKER_OT_segment_add", "FREETALKER_OT_export_bvh")


def test_register_unregister_cycles(addon):
    for _ in range(3):
        addon.unregister()
        assert not hasattr(bpy.types.Scene, "freetalker")
        assert not any(hasattr(bpy.types, name) for name in OPERATORS)
        addon.register()
        assert hasattr(bpy.types.Scene, "freetalker")
        assert all(hasattr(bpy.types, name) for name in OPERATORS)
    assert props.steps(bpy.context.scene.freetalker) == 4  # the scene's settings survive the cycles


def test_add_rig_builds_the_smplx_skeleton_in_blender_axes(fresh_scene):
    assert bpy.ops.freetalker.add_rig() == {"FINISHED"}
    rig = fresh_scene.freetalker.target
    assert rig is not None and rig.name == "SMPLX-neutral" and rig.type == "ARMATURE"
    skeleton = ft.smplx_skeleton()
    bones = rig.data.bones
    assert len(bones) == 56 and "root" in bones and bones["root"].parent is None
    assert bones["pelvis"].parent.name == "root"
    for j, name in enumerate(skeleton.names):
        parent = skeleton.parents[j]
        assert bones[name].parent.name == ("root" if parent < 0 else skeleton.names[parent])
    heads = np.array([tuple(bones[n].head_local) for n in skeleton.names])
    assert np.allclose(heads, axes.vectors_to_blender(np.asarray(skeleton.rest)), atol=1e-6)
    assert heads[15, 2] > heads[0, 2] > heads[7, 2]       # head above pelvis above the left ankle: Z up
    assert heads[16, 0] > 0 > heads[17, 0]                 # left shoulder on +X
    assert all(pb.rotation_mode == "QUATERNION" for pb in rig.pose.bones)


def test_the_rig_has_a_skinned_proxy_body(fresh_scene):
    bpy.ops.freetalker.add_rig()
    rig = fresh_scene.freetalker.target
    body = bpy.data.objects["SMPLX-proxy-neutral"]
    assert body.parent == rig and body.type == "MESH" and len(body.data.vertices) > 1000
    modifier = body.modifiers["Armature"]
    assert modifier.type == "ARMATURE" and modifier.object == rig
    groups = {g.name for g in body.vertex_groups}
    assert groups <= {b.name for b in rig.data.bones} and "pelvis" in groups and "root" not in groups


def test_segments_are_saved_in_the_blend(fresh_scene, tmp_path, speech_wav):
    add_segment(fresh_scene, 1, 97, text="walks forward", gamma=1.5)
    add_segment(fresh_scene, 97, 200, audio=speech_wav, gamma=0.0, audio_offset=0.25)
    fresh_scene.freetalker.segments[1].use_seed = True
    fresh_scene.freetalker.segments[1].seed = 11
    path = str(tmp_path / "segments.blend")
    bpy.ops.wm.save_as_mainfile(filepath=path)
    bpy.ops.wm.read_homefile(app_template="")
    assert len(bpy.context.scene.freetalker.segments) == 0
    bpy.ops.wm.open_mainfile(filepath=path)
    segs = bpy.context.scene.freetalker.segments
    assert [(s.start_frame, s.end_frame, s.text, s.gamma) for s in segs] == [(1, 97, "walks forward", 1.5),
                                                                            (97, 200, "", 0.0)]
    assert segs[1].audio == speech_wav and abs(segs[1].audio_offset - 0.25) < 1e-6 and segs[1].seed == 11


def test_segment_list_operators(fresh_scene):
    scene = fresh_scene
    scene.frame_start, scene.frame_end = 1, 96
    assert bpy.ops.freetalker.segment_add_range() == {"FINISHED"}
    assert bpy.ops.freetalker.segment_add() == {"FINISHED"}        # 4 s after the last one
    segs = scene.freetalker.segments
    assert [(s.start_frame, s.end_frame) for s in segs] == [(1, 97), (97, 193)]
    segs[0].text = "waves"
    scene.freetalker.active_segment = 0
    assert bpy.ops.freetalker.segment_duplicate() == {"FINISHED"}
    assert [(s.start_frame, s.end_frame, s.text) for s in segs][2] == (193, 289, "waves")
    assert bpy.ops.freetalker.segment_move(direction="UP") == {"FINISHED"}
    assert [s.start_frame for s in segs] == [1, 193, 97] and scene.freetalker.active_segment == 1
    assert bpy.ops.freetalker.segment_remove() == {"FINISHED"}
    assert [s.start_frame for s in segs] == [1, 97]
    strips = sorted((s.frame_final_start, s.frame_final_end, s.name, s.type) for s in sequencer_strips.our_strips(scene))
    assert strips == [(1, 97, "FT 1 (waves)", "TEXT"), (97, 193, "FT 2 (idle)", "COLOR")]


@needs_audio
def test_a_segment_from_a_sound_strip(fresh_scene, speech_wav):
    """Its frames, file and trimmed start become the segment."""
    scene = fresh_scene
    strip = compat.strips(scene, create=True).new_sound("talk", speech_wav, 3, 200)
    strip.frame_offset_start = 12
    scene.sequence_editor.active_strip = strip
    assert bpy.ops.freetalker.segment_add_strip() == {"FINISHED"}
    segs = scene.freetalker.segments
    new = segs[len(segs) - 1]
    assert (new.start_frame, new.end_frame) == (212, strip.frame_final_end)
    assert new.audio == speech_wav and abs(new.audio_offset - 0.5) < 1e-6 and new.gamma == 0.0
    # The user's own strip already plays that speech: no second sound strip, a colour placeholder shows the segment.
    assert [s.name for s in compat.all_strips(scene) if s.type == "SOUND"] == ["talk"]
    assert [s.type for s in sequencer_strips.our_strips(scene)] == ["COLOR"]


def test_every_icon_the_panels_name_exists_in_this_blender():
    """Panels cannot be drawn headless; an icon a Blender renamed would only fail once a user opens the tab."""
    import glob
    import re
    icons = {i.identifier for i in bpy.types.UILayout.bl_rna.functions["prop"].parameters["icon"].enum_items}
    addon = os.path.join(ROOT, "addon", "freetalker_blender")
    used = set()
    for path in glob.glob(os.path.join(addon, "**", "*.py"), recursive=True):
        with open(path, encoding="utf-8") as f:
            used |= set(re.findall(r'icon="([A-Z0-9_]+)"', f.read()))
    assert used and not used - icons, sorted(used - icons)
