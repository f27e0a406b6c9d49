"""Renders the still in docs/images/addon_demo_frame.png from the demo's .blend (Workbench, 480x270).

    blender -b build-addon/demo/demo.blend -P assets/examples/render_demo_frame.py -- OUT.png [FRAME]

A UI screenshot cannot be taken headless, so the docs show this render of the rig with generated
motion (timeline marker and frame stamped in) and describe the panel layout in words.
"""
import sys

import bpy

argv = sys.argv[sys.argv.index("--") + 1:]
out, frame = argv[0], int(argv[1]) if len(argv) > 1 else 100
scene = bpy.context.scene
render = scene.render
render.resolution_x, render.resolution_y, render.resolution_percentage = 480, 270, 100
render.use_stamp = True
for key in ("date", "time", "render_time", "memory", "hostname", "camera", "lens", "scene", "filename",
            "frame_range"):
    setattr(render, "use_stamp_" + key, False)
render.use_stamp_frame = render.use_stamp_marker = render.use_stamp_note = True
render.stamp_note_text = "FreeTalker add-on demo (default model)"
render.stamp_font_size = 11
scene.display.shading.color_type = "OBJECT"
bpy.data.objects["SMPLX-proxy-neutral"].color = (0.9, 0.55, 0.3, 1.0)
render.image_settings.file_format, render.image_settings.color_mode = "PNG", "RGB"
render.image_settings.compression = 100
scene.frame_set(frame)
render.filepath = out
bpy.ops.render.render(write_still=True)
