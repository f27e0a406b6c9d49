"""Renders the README's strip of frames from the add-on demo's .blend: six moments of the talk side by
side (Workbench), each stamped with its time and the segment playing.

    assets/examples/run_addon_demo.sh                      # writes build-addon/demo/demo.blend
    blender -b build-addon/demo/demo.blend -P assets/examples/render_demo_strip.py -- docs/images/default_model_demo.png

Optional after OUT.png: the seconds to show (default 1 3 5.5 7.5 10 11.5).
"""
import os
import sys
import tempfile

import bpy
import numpy as np

argv = sys.argv[sys.argv.index("--") + 1:]
out = os.path.abspath(argv[0])
seconds = [float(s) for s in argv[1:]] or [1.0, 3.0, 5.5, 7.5, 10.0, 11.5]
scene = bpy.context.scene
render = scene.render
render.resolution_x, render.resolution_y, render.resolution_percentage = 360, 400, 100
render.use_stamp = True
for key in ("date", "time", "render_time", "memory", "hostname", "camera", "lens", "scene", "filename",
            "frame_range", "frame"):
    setattr(render, "use_stamp_" + key, False)
render.use_stamp_marker = render.use_stamp_note = True
render.stamp_font_size = 13
scene.display.shading.color_type = "OBJECT"
proxy = next((o for o in bpy.data.objects if o.name.startswith("SMPLX-proxy")), None)
if proxy is not None:
    proxy.color = (0.9, 0.55, 0.3, 1.0)
render.image_settings.file_format, render.image_settings.color_mode = "PNG", "RGBA"
if scene.camera is not None and scene.camera.data.type == "PERSP":
    scene.camera.data.lens *= 1.5   # the demo's camera frames a 16:9 stage; a tile shows the speaker

fps = scene.render.fps / scene.render.fps_base
tiles = []
with tempfile.TemporaryDirectory() as tmp:
    for k, s in enumerate(seconds):
        frame = max(scene.frame_start, min(scene.frame_end, int(round(s * fps))))
        scene.frame_set(frame)
        render.stamp_note_text = f"{s:.1f} s"
        render.filepath = os.path.join(tmp, f"tile{k}.png")
        bpy.ops.render.render(write_still=True)
        image = bpy.data.images.load(render.filepath)
        pixels = np.empty(image.size[0] * image.size[1] * 4, dtype=np.float32)
        image.pixels.foreach_get(pixels)
        tiles.append(pixels.reshape(image.size[1], image.size[0], 4))
        bpy.data.images.remove(image)

gap = np.ones((tiles[0].shape[0], 6, 4), dtype=np.float32)
strip = np.concatenate([x for t in tiles for x in (t, gap)][:-1], axis=1)
result = bpy.data.images.new("strip", width=strip.shape[1], height=strip.shape[0], alpha=True)
result.pixels.foreach_set(strip.ravel())
result.filepath_raw = out
result.file_format = "PNG"
result.save()
print(f"render_demo_strip: wrote {out} ({strip.shape[1]}x{strip.shape[0]}, {len(tiles)} frames)")
