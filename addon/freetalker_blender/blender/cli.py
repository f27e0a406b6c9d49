"""Headless batch, in a Blender executable or in Blender as a Python module (PyPI's `bpy`):

    blender -b [scene.blend] -P <add-on>/cli.py -- TIMELINE.json [options]
    blender -b scene.blend -P <add-on>/cli.py -- --scene [options]            # the .blend's own segments
    python <add-on>/cli.py -- TIMELINE.json [--open scene.blend] [options]     # a Python with bpy

Runs the same synchronous generate function as the Generate button (timers never fire in
background mode), creates the rig if the scene has none, places the sound strips, optionally
exports, saves and renders (audio muxed into movies where this Blender has audio). The outputs
follow the native CLI's policy (core/output_set.py): checked before any work (never an input, the
right extension, a writable folder), written to temporaries and renamed into place together, so a
failure or Ctrl-C leaves no new file and no temporary. `main(argv)` returns the exit status: 0 on
success, 1 on any failure (with one readable line on stderr), 2 for bad arguments, 130 after Ctrl-C
(core/interrupts.py; the first Ctrl-C stops generation after the current step, also under -b).
"""
from __future__ import annotations

import argparse
import json
import math
import os
import sys

import bpy

from ..core import bone_map, gesture_styles, timeline as timeline_rules
from ..core.interrupts import EXIT_CODE as CANCELLED, Interrupts
from ..core.output_set import OutputError, OutputSet
from . import compat, exports, generate, native, props, rig as rig_module, sequencer_strips

ENGINES = ("WORKBENCH", "EEVEE", "CYCLES")
MOVIE_CONTAINERS = {".mp4": "MPEG4", ".mkv": "MKV", ".mov": "QUICKTIME", ".avi": "AVI"}
IMAGE_FORMATS = {".png": "PNG", ".jpg": "JPEG", ".jpeg": "JPEG"}
LARGEST_SEED = 2 ** 31 - 1  # Blender integer properties are 32-bit


class CliError(Exception):
    pass


def parser():
    p = argparse.ArgumentParser(prog="blender -b [scene.blend] -P cli.py --  |  python cli.py --",
                                description="Generate FreeTalker motion for a timeline inside Blender.")
    p.add_argument("timeline", nargs="?", help="timeline JSON (docs/TIMELINE.md); relative audio paths are next to "
                                               "it; without 'fps' it is at the scene's frame rate")
    p.add_argument("--scene", action="store_true", help="no JSON: generate from the segments of the opened .blend, "
                                                        "as its Sequencer strips show them")
    p.add_argument("--open", metavar="SCENE.blend", help="start from this .blend (the same as giving it to "
                                                         "`blender -b` before -P; the only way under the bpy module)")
    p.add_argument("--save", metavar="OUT.blend", help="save the scene")
    p.add_argument("--render", metavar="OUT", help="render: a movie (.mp4/.mkv, with the speech) or one image (.png)")
    p.add_argument("--engine", default="WORKBENCH", type=str.upper, choices=ENGINES)
    p.add_argument("--resolution", default="640x360", help="WIDTHxHEIGHT (default 640x360)")
    p.add_argument("--frame", type=int, help="the frame an image render shows (default: the middle of the motion)")
    p.add_argument("--steps", type=int, help="denoising steps (default: the scene's setting; Draft: the few steps "
                                             "the model's card names, else 50)")
    p.add_argument("--method", choices=("ddpm", "ddim"), help="sampler (default: the scene's setting)")
    p.add_argument("--gestures", type=str.upper, choices=tuple(gesture_styles.STYLES),
                   help="how strongly speech drives the motion (default: the scene's setting, As trained; "
                        "docs/ADDON.md)")
    p.add_argument("--foot-planting", choices=("on", "off"),
                   help="on: a foot on the floor stays put (default: the scene's Plant Feet, on)")
    p.add_argument("--seed", type=int, help="seed (default: the timeline's)")
    p.add_argument("--threads", type=int, help="CPU threads (0 = all)")
    p.add_argument("--model", help="model file (.ftm); default: preferences, else the bundled default model")
    p.add_argument("--bvh", metavar="OUT.bvh", help="also export the motion as SMPL-X BVH")
    p.add_argument("--npz", metavar="OUT.npz", help="also export the motion as AMASS-style npz")
    p.add_argument("--fbx", metavar="OUT.fbx", help="also export rig + motion as FBX")
    p.add_argument("--target", metavar="ARMATURE", help="key this armature of the scene (your character: Mixamo, "
                                                         "Rigify, Unreal, BVH or any rig with a bone map) instead "
                                                         "of the SMPL-X rig; no SMPL-X rig is needed then")
    return p


def read_timeline(path: str, scene_fps: float) -> dict:
    """The timeline as `freetalker.load_timeline` checks and normalises it (seconds, absolute audio paths).

    Python only reads the JSON's syntax, to give a timeline without `fps` the scene's rate, so its
    frames are scene frames and its seconds land on the right frames; every rule is the native one.
    """
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except OSError as e:
        raise CliError(f"{path}: cannot open the timeline file ({e.strerror})") from None
    except json.JSONDecodeError as e:
        raise CliError(f"{path}: not valid JSON ({e})") from None
    if isinstance(data, dict) and "fps" not in data:
        data["fps"] = scene_fps
    try:
        loaded = native.load().load_timeline(data, os.path.dirname(os.path.abspath(path)))
    except native.NativeModuleMissing as e:
        raise CliError(str(e)) from None
    except (ValueError, OSError) as e:  # OSError: FileNotFoundError for a segment's missing audio file
        # "timeline: segment 1: …" → "talk.json: segment 1: …" (the native messages count as the list does)
        raise CliError(f"{path}: {str(e).removeprefix('timeline: ')}") from None
    for where, seed in [("the timeline", loaded["seed"])] + [(f"segment {i + 1}", s.get("seed"))
                                                             for i, s in enumerate(loaded["segments"])]:
        if seed is not None and not 0 <= seed <= LARGEST_SEED:
            raise CliError(f"{path}: {where}: seed {seed!r} must be an integer in [0, {LARGEST_SEED}] inside Blender")
    return loaded


def set_scene_fps(scene, fps: float):
    whole = max(1, int(math.ceil(fps - 1e-9)))
    scene.render.fps, scene.render.fps_base = whole, whole / fps


def load_segments(scene, timeline: dict):
    """Fills the scene's segment list from a loaded timeline, at the scene's frame rate."""
    settings = scene.freetalker
    settings.segments.clear()
    for s in timeline_rules.segments_from_seconds(timeline, compat.scene_fps(scene), scene.frame_start):
        item = settings.segments.add()
        item.start_frame, item.end_frame, item.text = s.start_frame, s.end_frame, s.text
        item.audio, item.audio_offset, item.gamma = s.audio, s.audio_offset, s.gamma
        item.use_seed = s.seed is not None
        item.seed = int(s.seed or 0)
        props.set_arrival(item, s.arrive)
    settings.seed = int(timeline["seed"])
    # The timeline's own keys replace any the opened .blend kept (they belong to another talk).
    settings.pose_keys.clear()
    for frame, data in timeline_rules.stored_keys(timeline, compat.scene_fps(scene), scene.frame_start):
        key = settings.pose_keys.add()
        key.frame, key.data = frame, data
    settings.keep_keys = True


def segments_from_strips(scene):
    """--scene: the .blend's own segment list, after reading its Sequencer strips back (the user's moves)."""
    if not bpy.data.filepath:
        raise CliError("--scene needs a .blend: `blender -b scene.blend -P cli.py -- --scene` or --open scene.blend")
    sequencer_strips.sync(scene)
    count = len(scene.freetalker.segments)
    if not count:
        raise CliError(f"--scene: {os.path.basename(bpy.data.filepath)} has no FreeTalker segments")
    print(f"FreeTalker: {count} segment(s) from the scene's Sequencer strips")


def stage_empty_scene(context, rig):
    """A camera that follows the pelvis, a sun and a floor, for scenes the CLI started from nothing."""
    scene = context.scene
    camera = bpy.data.objects.new("FreeTalker camera", bpy.data.cameras.new("FreeTalker camera"))
    camera.location = (0.0, -5.0, 0.6)
    follow = camera.constraints.new("COPY_LOCATION")  # keeps the speaker in frame wherever they walk
    follow.target, follow.subtarget, follow.use_offset, follow.use_z = rig, bone_map.PELVIS, True, False
    track = camera.constraints.new("TRACK_TO")
    track.target, track.subtarget = rig, bone_map.PELVIS
    track.track_axis, track.up_axis = "TRACK_NEGATIVE_Z", "UP_Y"
    scene.collection.objects.link(camera)
    scene.camera = camera
    sun = bpy.data.objects.new("FreeTalker sun", bpy.data.lights.new("FreeTalker sun", "SUN"))
    sun.rotation_euler = (0.7, 0.1, 0.5)
    scene.collection.objects.link(sun)
    # SMPL-X rest joints put the pelvis 0.35 m below the origin: the floor goes under the rest feet.
    floor = min(bone.head_local.z for bone in rig.data.bones) - 0.03
    bpy.ops.mesh.primitive_plane_add(size=40.0, location=(0.0, 0.0, floor))
    context.active_object.name = "FreeTalker floor"
    if scene.world is None:
        scene.world = bpy.data.worlds.new("FreeTalker world")
    scene.world.color = (0.35, 0.37, 0.4)
    context.view_layer.objects.active = rig


def parse_resolution(resolution: str):
    try:
        width, height = (int(v) for v in resolution.lower().split("x"))
        assert width > 0 and height > 0
    except (ValueError, AssertionError):
        raise CliError(f"--resolution {resolution!r}: expected WIDTHxHEIGHT, e.g. 640x360") from None
    return width, height


def configure_render(scene, path: str, engine: str, size):
    width, height = size
    render = scene.render
    render.engine = compat.render_engine_id(engine)
    render.resolution_x, render.resolution_y, render.resolution_percentage = width, height, 100
    if engine == "CYCLES":
        scene.cycles.samples = 16
        scene.cycles.device = "CPU"
    extension = os.path.splitext(path)[1].lower()
    if extension in MOVIE_CONTAINERS:
        compat.set_file_format(render.image_settings, "FFMPEG")
        render.ffmpeg.format = MOVIE_CONTAINERS[extension]
        render.ffmpeg.codec = "H264"
        render.ffmpeg.constant_rate_factor = "MEDIUM"
        if compat.has_audio():
            render.ffmpeg.audio_codec = "AAC"  # the speech strips are muxed into the movie
            render.ffmpeg.audio_channels = "MONO"
        else:
            render.ffmpeg.audio_codec = "NONE"
            print("FreeTalker: warning: this Blender is built without audio (Audaspace): the movie has no sound",
                  flush=True)
        return True
    compat.set_file_format(render.image_settings, IMAGE_FORMATS[extension])
    return False


def render_to(scene, path: str, movie: bool, frame):
    path = os.path.abspath(path)
    scene.render.filepath = path
    scene.render.use_file_extension = False
    if movie:
        bpy.ops.render.render(animation=True)
        written = scene.render.frame_path(frame=scene.frame_start)
        if written != path and os.path.isfile(written):  # Blender may add the frame range to the name
            os.replace(written, path)
    else:
        scene.frame_set(frame)
        bpy.ops.render.render(write_still=True)
    if not os.path.isfile(path) or os.path.getsize(path) == 0:
        raise CliError(f"rendering wrote nothing to {path}")


def open_scene(path):
    """The scene to work in: the --open .blend, the one Blender was started with, else an empty one."""
    if path:
        if not os.path.isfile(path):
            raise CliError(f"--open {path}: no such .blend file")
        try:
            bpy.ops.wm.open_mainfile(filepath=os.path.abspath(path))
        except RuntimeError as e:
            raise CliError(f"--open {path}: Blender cannot read it ({str(e).strip()})") from None
    elif not bpy.data.filepath:  # no .blend given: start from an empty scene, not Blender's cube
        bpy.ops.wm.read_homefile(use_empty=True)
    return bpy.context.scene


def named_target(scene, name: str):
    """The armature `--target` names; CliError listing the scene's armatures when there is no such one."""
    found = scene.objects.get(name)
    if found is None or found.type != "ARMATURE":
        armatures = sorted(o.name for o in scene.objects if o.type == "ARMATURE")
        what = "is not an armature" if found is not None else "is not in the scene"
        raise CliError(f'--target {name}: "{name}" {what} (armatures here: {", ".join(armatures) or "none"})')
    scene.freetalker.target = found
    return found


def prepare_rig(context, target_name=None):
    """The --target armature, else the scene's SMPL-X rig, or a new one (staged with camera, light and floor
    in an empty scene)."""
    scene = context.scene
    if target_name:
        return named_target(scene, target_name)
    try:
        names = list(native.load().smplx_skeleton().names)
    except native.NativeModuleMissing as e:
        raise CliError(str(e)) from None
    rig = rig_module.find_rig(scene, names)
    if rig is None:
        rig = rig_module.create_rig(context)
        print(f"FreeTalker: added the rig {rig.name}")
        if scene.camera is None:
            stage_empty_scene(context, rig)
    scene.freetalker.target = rig
    return rig


def declare_outputs(args, scene) -> OutputSet:
    """Every file the run will write, checked before any work against every file it reads."""
    reads = [args.timeline, args.open, bpy.data.filepath, generate.resolved_model_path(args.model or "")]
    reads += [bpy.path.abspath(item.audio) for item in scene.freetalker.segments if item.audio]
    outputs = OutputSet(reads)
    try:
        for option, path, extensions in (("--bvh", args.bvh, (".bvh",)), ("--npz", args.npz, (".npz",)),
                                         ("--fbx", args.fbx, (".fbx",)), ("--save", args.save, (".blend",)),
                                         ("--render", args.render, tuple(MOVIE_CONTAINERS) + tuple(IMAGE_FORMATS))):
            if path:
                outputs.add(path, extensions, option)
    except OutputError as e:
        raise CliError(str(e)) from None
    return outputs


def run(args) -> None:
    scene = open_scene(args.open)
    if args.scene:
        segments_from_strips(scene)
    else:
        timeline = read_timeline(args.timeline, compat.scene_fps(scene))
        if abs(timeline["fps"] - compat.scene_fps(scene)) > 1e-9:
            print(f"FreeTalker: scene frame rate set to the timeline's {timeline['fps']:g} fps")
            set_scene_fps(scene, timeline["fps"])
        load_segments(scene, timeline)
    if args.gestures:
        scene.freetalker.gestures = args.gestures
    if args.foot_planting:
        scene.freetalker.plant_feet = args.foot_planting == "on"
    outputs = declare_outputs(args, scene)
    size = parse_resolution(args.resolution) if args.render else None
    rig = prepare_rig(bpy.context, args.target)
    cancel = native.load().CancelFlag()
    with Interrupts(cancel, on_abort=outputs.discard) as interrupts:
        with interrupts.generating():
            action = generate.generate_now(scene, progress=_progress, warn=_warn, cancel=cancel, steps=args.steps,
                                           seed=args.seed, method=args.method, threads=args.threads,
                                           model=args.model)
        first, last = (int(round(v)) for v in action.frame_range)
        scene.frame_start, scene.frame_end = first, last
        print(f"FreeTalker: {action.name} on {rig.name}: {scene.freetalker.last_report}")
        with outputs.writing() as temporary:
            write_outputs(args, scene, rig, temporary, interrupts, size, (first + last) // 2)
    for path in outputs.targets:
        print(f"FreeTalker: wrote {path}")


def write_outputs(args, scene, rig, temporary, interrupts, size, middle_frame):
    """Exports, the .blend and the render, each to its temporary (renamed into place by the caller)."""
    for path in (args.bvh, args.npz, args.fbx):
        if path:
            exports.write(rig, temporary(path))
    movie = configure_render(scene, args.render, args.engine, size) if args.render else False
    if args.save:  # a copy: the open file stays the one the user gave (and keeps its name)
        bpy.ops.wm.save_as_mainfile(filepath=os.path.abspath(temporary(args.save)), copy=True)
    if args.render:
        with interrupts.rendering():
            render_to(scene, temporary(args.render), movie, args.frame if args.frame is not None else middle_frame)


def _progress(stage, fraction):
    print(f"FreeTalker: {stage} {100 * fraction:3.0f}%", flush=True)


def _warn(text):
    print(f"FreeTalker: warning: {text}", flush=True)


def main(argv) -> int:
    try:
        args = parser().parse_args(argv)
        if bool(args.scene) == bool(args.timeline):
            parser().error("give a TIMELINE.json or --scene (the opened .blend's segments), not both or neither")
    except SystemExit as e:  # argparse already printed the usage and the problem
        return int(e.code or 0) and 2
    try:
        run(args)
    except (CliError, OutputError, generate.GenerationError, exports.ExportError, native.NativeModuleMissing) as e:
        print(f"freetalker: error: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print("freetalker: cancelled: nothing was written", file=sys.stderr)
        return CANCELLED
    except Exception as e:  # anything unexpected: still one line, not a traceback
        print(f"freetalker: error: {type(e).__name__}: {e}", file=sys.stderr)
        return 1
    return 0


_command_handles = []


def register():
    """Blender 4.2+ also runs the CLI as `blender -c freetalker TIMELINE.json [options]` (not in 3.4).

    Only an executable has that command line. The bpy module (4.2, 4.5) also crashes on exit when a
    command is still registered then, so there it is not registered at all.
    """
    if hasattr(bpy.utils, "register_cli_command") and compat.has_executable():
        _command_handles.append(bpy.utils.register_cli_command("freetalker", main))


def unregister():
    while _command_handles:
        bpy.utils.unregister_cli_command(_command_handles.pop())
