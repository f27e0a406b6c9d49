"""Real screenshots of the add-on's UI for the docs (docs/images/addon_*.png).

    xvfb-run -a -s "-screen 0 1600x1100x24" blender --factory-startup -P tools/screenshot_addon_ui.py -- OUT.png \
        [--view main|sequencer|bone-map|marks]

Registers the add-on from this checkout (native module from $FT_BUILD_DIR/python, default build/) and
saves a screenshot of the whole window. Views:

- main (default; docs/images/addon_ui.png): the rig and three segments, generated with the bundled
  default model, the 3D viewport's sidebar on its FreeTalker tab;
- sequencer (docs/images/addon_sequencer.png): assets/examples/addon_demo.json (its speech synthesised
  with espeak-ng, as assets/examples/run_addon_demo.sh does) loaded as the segments and generated, the
  large area turned into the Video Sequencer framing the add-on's strips, segment 2's text strip
  active and the sidebar's FreeTalker tab showing its segment;
- bone-map (docs/images/addon_bone_map.png): a small armature with Mixamo bone names as the Rig, its
  Bone Map filled from the detected map (*From Detected Map*), the sidebar showing the Bone Map panel;
- marks (docs/images/addon_marks.png): a walk to an empty ("Podium mark") and a kept pose (Keep This
  Pose at frame 180, then generated again), the walk segment's Walk to a Mark fields and the Generate
  panel's Keep My Keys list in the sidebar.

On 3.4 a sidebar's tab cannot be switched from Python: the built-in tabs are taken away so ours shows.
"""
import math
import os
import shutil
import subprocess
import sys
import tempfile
import wave

import bpy
import numpy as np

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.join(ROOT, "addon"))
sys.path.insert(0, os.path.join(os.environ.get("FT_BUILD_DIR", os.path.join(ROOT, "build")), "python"))
import freetalker_blender  # noqa: E402
from freetalker_blender.blender import (bone_map_editor, cli, compat, generate, native, rig, sequencer_strips,  # noqa: E402
                                        timeline_sync)
from freetalker_blender.core import axes, bone_map_files, strip_sync  # noqa: E402

ARGS = sys.argv[sys.argv.index("--") + 1:]
OUT = os.path.abspath(ARGS[0])
VIEW = ARGS[ARGS.index("--view") + 1] if "--view" in ARGS else "main"
SPEECH = "Good morning everyone. Today I want to show you how a speaker moves while talking."
BODY_JOINTS = 22  # SMPL-X's body joints come first; the screenshot's character has no fingers


def mixamo_body_bones(joint_names) -> dict:
    """SMPL-X body joint → its Mixamo bone, the first name the shipped map (assets/bone_maps/mixamo.txt) gives."""
    path = os.path.join(ROOT, "assets", "bone_maps", "mixamo.txt")
    with open(path, encoding="utf-8") as f:
        bone_map = bone_map_files.parse(f.read(), path, joint_names)
    return {joint: names[0] for joint, names in bone_map_files.expected_names(bone_map, joint_names[:BODY_JOINTS]).items()
            if names}


def open_scratch_file():
    # The factory splash only goes away when a file is opened: save the start-up scene and open it.
    scratch = os.path.splitext(OUT)[0] + "_scene.blend"
    bpy.ops.wm.save_as_mainfile(filepath=scratch)
    bpy.ops.wm.open_mainfile(filepath=scratch)
    bpy.app.timers.register(setup, first_interval=0.5, persistent=True)


def setup():
    freetalker_blender.register()
    scene = bpy.context.scene
    for obj in list(bpy.data.objects):
        if obj.type == "MESH":
            bpy.data.objects.remove(obj)
    scene.render.fps = 24
    scene.frame_start, scene.frame_end = 1, 240
    window = bpy.context.window_manager.windows[0]
    area = next(a for a in window.screen.areas if a.type == "VIEW_3D")
    VIEWS[VIEW](scene, window, area)
    bpy.app.timers.register(shoot, first_interval=2.0, persistent=True)


def main_view(scene, window, area):
    with bpy.context.temp_override(window=window, area=area):
        rig.create_rig(bpy.context)
    for start, end, text, gamma in [(1, 97, "a person walks forward and waves", 1.0),
                                    (97, 169, "talks and gestures with both hands", 0.5), (169, 241, "bows", 1.0)]:
        item = scene.freetalker.segments.add()
        item.start_frame, item.end_frame, item.text, item.gamma = start, end, text, gamma
    scene.freetalker.steps_preset = "DRAFT"
    generate.generate_now(scene, steps=8, method="ddim")
    scene.frame_set(60)
    figure = next(o for o in scene.objects if o.type == "ARMATURE")
    scene.freetalker.target = figure
    frame_in_viewport(window, area, figure)
    show_sidebar_tab(area, "VIEW_3D", "FreeTalker")


def sequencer_view(scene, window, area):
    with bpy.context.temp_override(window=window, area=area):
        rig.create_rig(bpy.context)
    scene.frame_end = 288
    cli.load_segments(scene, cli.read_timeline(demo_timeline(), 24.0))
    sequencer_strips.sync(scene)
    generate.generate_now(scene, steps=8, method="ddim")
    scene.frame_set(130)
    area.type = "SEQUENCE_EDITOR"
    area.spaces.active.view_type = "SEQUENCER"
    area.spaces.active.show_region_ui = True
    select_text_strip(scene, 1)
    show_sidebar_tab(area, "SEQUENCE_EDITOR", "FreeTalker")
    bpy.context.preferences.view.smooth_view = 0  # the view jumps, so the screenshot sees it framed
    bpy.app.timers.register(lambda: frame_strips(window, area, scene), first_interval=1.0)


def marks_view(scene, window, area):
    """Walk to a Mark and Keep My Keys (issue 19 §3–4): a walk to an empty, then a kept pose."""
    with bpy.context.temp_override(window=window, area=area):
        rig.create_rig(bpy.context)
    figure = next(o for o in scene.objects if o.type == "ARMATURE")
    scene.freetalker.target = figure
    mark = bpy.data.objects.new("Podium mark", None)
    mark.empty_display_type, mark.empty_display_size = "SINGLE_ARROW", 0.5
    scene.collection.objects.link(mark)
    mark.location, mark.rotation_euler = (1.0, -2.5, 0.0), (math.pi / 2, 0.0, 0.0)
    for start, end, text, gamma in [(1, 121, "a person walks forward", 2.5), (121, 241, "a person waves", 1.0)]:
        item = scene.freetalker.segments.add()
        item.start_frame, item.end_frame, item.text, item.gamma = start, end, text, gamma
    walk = scene.freetalker.segments[0]
    walk.use_arrive, walk.arrive_target = True, mark
    scene.freetalker.active_segment = 0
    generate.generate_now(scene, steps=8, method="ddim")
    scene.frame_set(180)  # keep a raised right arm at frame 180
    figure.pose.bones["right_shoulder"].rotation_quaternion = (0.62, 0.0, 0.48, 0.62)
    figure.pose.bones["right_elbow"].rotation_quaternion = (0.8823, 0.0, -0.4706, 0.0)
    bpy.context.view_layer.update()
    with bpy.context.temp_override(window=window, area=area):
        bpy.ops.freetalker.key_pose()
    generate.generate_now(scene, steps=8, method="ddim")
    scene.frame_set(120)
    frame_in_viewport(window, area, figure)
    mark.select_set(True)
    show_sidebar_tab(area, "VIEW_3D", "FreeTalker")


def demo_timeline() -> str:
    """addon_demo.json in a scratch folder, next to the speech it names (espeak-ng, or silence without it)."""
    folder = tempfile.mkdtemp(prefix="ft_screenshot_")
    speech = os.path.join(folder, "addon_demo_speech.wav")
    if shutil.which("espeak-ng"):
        subprocess.run(["espeak-ng", "-s", "150", "-w", speech, SPEECH], check=True)
    else:
        with wave.open(speech, "wb") as f:
            f.setnchannels(1), f.setsampwidth(2), f.setframerate(16000), f.writeframes(b"\0\0" * 16000 * 5)
    shutil.copy(os.path.join(ROOT, "assets", "examples", "addon_demo.json"), folder)
    return os.path.join(folder, "addon_demo.json")


def select_text_strip(scene, index):
    uid = scene.freetalker.segments[index].uid
    for strip in compat.all_strips(scene):
        strip.select = sequencer_strips.ours(strip) and str(strip[sequencer_strips.UID_KEY]) == uid \
            and strip.get(sequencer_strips.PART_KEY) == strip_sync.TEXT_PART
        if strip.select:
            scene.sequence_editor.active_strip = strip


def frame_strips(window, area, scene):
    """Frames all of the add-on's strips (view_selected: view_all leaves channel 31 under the time ruler)."""
    active = scene.sequence_editor.active_strip
    for strip in sequencer_strips.our_strips(scene) + timeline_sync.transition_strips(scene):
        strip.select = True
    region = next(r for r in area.regions if r.type == "WINDOW")
    with bpy.context.temp_override(window=window, area=area, region=region):
        bpy.ops.sequencer.view_selected()
    for strip in sequencer_strips.our_strips(scene) + timeline_sync.transition_strips(scene):
        strip.select = strip == active


def bone_map_view(scene, window, area):
    character = mixamo_character(scene)
    scene.freetalker.target = character
    with bpy.context.temp_override(window=window, area=area):
        bpy.ops.freetalker.bone_map_fill()
    panel = bone_map_editor.FREETALKER_PT_bone_map  # closed by default: register it open for the picture
    bpy.utils.unregister_class(panel)
    panel.bl_options = set()
    bpy.utils.register_class(panel)
    with bpy.context.temp_override(window=window, area=area, region=next(r for r in area.regions if r.type == "WINDOW")):
        bpy.ops.view3d.view_axis(type="FRONT")
    frame_in_viewport(window, area, character)
    show_sidebar_tab(area, "VIEW_3D", "FreeTalker")


def mixamo_character(scene):
    """An armature "Character" with a `mixamorig:` bone per mapped SMPL-X joint, at SMPL-X's rest pose."""
    skeleton = native.load().smplx_skeleton()
    names, parents = list(skeleton.names), [int(p) for p in skeleton.parents]
    mixamo = mixamo_body_bones(names)
    heads = axes.vectors_to_blender(np.asarray(skeleton.rest))
    armature = bpy.data.armatures.new("Character")
    character = bpy.data.objects.new("Character", armature)
    scene.collection.objects.link(character)
    bpy.context.view_layer.objects.active = character
    bpy.ops.object.mode_set(mode="EDIT")
    bones = {}
    for j, joint in enumerate(names):
        if joint not in mixamo:
            continue
        bone = armature.edit_bones.new("mixamorig:" + mixamo[joint])
        children = [k for k, p in enumerate(parents) if p == j and names[k] in mixamo]
        child = min(children, key=lambda k: names[k].startswith(("left_", "right_")), default=None)  # spine first
        bone.head = tuple(heads[j])
        bone.tail = tuple(heads[child]) if child is not None else tuple(heads[j] + (0.0, 0.0, 0.08))
        k = parents[j]
        while k >= 0 and names[k] not in bones:
            k = parents[k]
        bone.parent = bones.get(names[k]) if k >= 0 else None
        bones[joint] = bone
    bpy.ops.object.mode_set(mode="OBJECT")
    return character


def frame_in_viewport(window, area, figure):
    view = next(r for r in area.regions if r.type == "WINDOW")
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj == figure or obj.parent == figure)
    with bpy.context.temp_override(window=window, area=area, region=view):
        bpy.ops.view3d.view_selected()
    for obj in bpy.context.view_layer.objects:  # no active object: the Item tab has nothing to show
        obj.select_set(False)
    bpy.context.view_layer.objects.active = None
    area.spaces.active.show_region_ui = True
    area.spaces.active.shading.type = "SOLID"


def show_sidebar_tab(area, space_type, category):
    region = next(r for r in area.regions if r.type == "UI")
    if hasattr(region, "active_panel_category"):  # Blender ≥ 4.x
        region.active_panel_category = category
        return
    others = [p for p in bpy.types.Panel.__subclasses__() if getattr(p, "bl_space_type", "") == space_type
              and getattr(p, "bl_region_type", "") == "UI" and getattr(p, "bl_category", "") != category
              and p.is_registered and p.__module__.startswith("bl_ui")]  # Blender's own, not add-ons
    for panel in sorted(others, key=lambda p: not getattr(p, "bl_parent_id", "")):  # sub-panels first
        bpy.utils.unregister_class(panel)


def shoot():
    window = bpy.context.window_manager.windows[0]
    with bpy.context.temp_override(window=window):
        bpy.ops.screen.screenshot(filepath=OUT)
    print("screenshot:", OUT)
    os.remove(os.path.splitext(OUT)[0] + "_scene.blend")
    bpy.ops.wm.quit_blender()


VIEWS = {"main": main_view, "sequencer": sequencer_view, "bone-map": bone_map_view, "marks": marks_view}
bpy.app.timers.register(open_scratch_file, first_interval=0.5)
