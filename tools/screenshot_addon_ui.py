"""A real screenshot of the add-on's UI for the README (docs/images/addon_ui.png).

    xvfb-run -a -s "-screen 0 1600x900x24" blender --factory-startup -P tools/screenshot_addon_ui.py -- OUT.png

Registers the add-on from this checkout (native module from $FT_BUILD_DIR/python, default build/),
adds the rig and three segments, generates with the bundled default model, opens the sidebar's FreeTalker tab (on 3.4, by hiding the built-in Item/Tool/View tabs, which it
cannot switch away from) and saves a screenshot of the whole window.
"""
import os
import sys

import bpy

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
sys.path.insert(0, os.path.join(ROOT, "addon"))
sys.path.insert(0, os.path.join(os.environ.get("FT_BUILD_DIR", os.path.join(ROOT, "build")), "python"))
import freetalker_blender  # noqa: E402
from freetalker_blender.blender import generate, rig  # noqa: E402

OUT = os.path.abspath(sys.argv[sys.argv.index("--") + 1])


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
    view = next(r for r in area.regions if r.type == "WINDOW")
    for obj in bpy.context.view_layer.objects:
        obj.select_set(obj == figure or obj.parent == figure)
    with bpy.context.temp_override(window=window, area=area, region=view):
        bpy.ops.view3d.view_selected()
    for obj in bpy.context.view_layer.objects:  # no active object: the Item tab has nothing to show
        obj.select_set(False)
    bpy.context.view_layer.objects.active = None
    space = area.spaces.active
    space.show_region_ui = True
    space.shading.type = "SOLID"
    region = next(r for r in area.regions if r.type == "UI")
    if hasattr(region, "active_panel_category"):  # Blender ≥ 4.x
        region.active_panel_category = "FreeTalker"
    else:  # 3.4 cannot switch tabs from Python: take the built-in sidebar tabs away so ours shows
        for panel in bpy.types.Panel.__subclasses__():
            if (getattr(panel, "bl_space_type", "") == "VIEW_3D" and getattr(panel, "bl_region_type", "") == "UI"
                    and getattr(panel, "bl_category", "") in ("Item", "Tool", "View")):
                bpy.utils.unregister_class(panel)
    bpy.app.timers.register(shoot, first_interval=2.0, persistent=True)


def shoot():
    window = bpy.context.window_manager.windows[0]
    with bpy.context.temp_override(window=window):
        bpy.ops.screen.screenshot(filepath=OUT)
    print("screenshot:", OUT)
    os.remove(os.path.splitext(OUT)[0] + "_scene.blend")
    bpy.ops.wm.quit_blender()


bpy.app.timers.register(open_scratch_file, first_interval=0.5)
