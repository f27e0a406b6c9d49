"""One generation, start to finish: scene → request → native generate → a NEW action on the rig.

The three steps are separate so the modal UI operator can run `run()` on a worker thread while the
headless CLI and background scripts call `generate_now()`, which does all three synchronously
(timers and modal operators never run in `blender -b`). Only `gather()` and `apply()` touch bpy,
and `apply()` is all-or-nothing: when it fails, the scene is put back as it was.
"""
from __future__ import annotations

import datetime
import json
import os
import sys
from dataclasses import dataclass, field

import bpy

from ..core import (bone_map, gesture_styles, keyframe_arrays, pose_keys, resample, rig_pose, sampling_presets,
                    segments as segment_rules, timeline, vocabulary)
from . import (compat, keyframes, native, prefs, props, retarget, rig as rig_module, sequencer_strips, takes,
               timeline_sync)


class GenerationError(Exception):
    """A problem worth telling the user in one sentence (never shown as a traceback)."""


@dataclass
class Request:
    timeline: dict
    segments: list
    origin_frame: int
    fps: float
    model: str
    steps: int
    method: str
    seed: int
    threads: int
    rig_name: str
    smoothing: float = 0.0       # over the whole motion: a distilled draft model's own (its card), else none
    eta: float = 0.0             # DDIM's stochasticity: the card's draft setting (core/sampling_presets.py), else 0
    speech_guidance: float = 1.0 # the Gestures style's (core/gesture_styles.py) …
    speech_smoothing: float = 0.0  # … and its smoothing of the frames with speech
    foot_planting: bool = True   # Plant Feet
    warnings: list = field(default_factory=list)
    base: dict | None = None     # Regenerate Segment: the take it changes (takes.py) …
    regenerate: list | None = None  # … and the positions of the segments sampled again


def resolved_model_path(model: str = "") -> str:
    """The model file generate() will read: the given one, the preferences', else the bundled default
    (the torch-free module's default_model_path(), so panels can show it while drawing)."""
    chosen = model or prefs.get().model_path
    if chosen:
        return bpy.path.abspath(chosen)
    return native.load().default_model_path()


_vocabularies: dict = {}


def unknown_words_function(model_path: str):
    """prompt → words the model's text encoder never saw, or None when the model has no builtin vocabulary."""
    text = vocabulary.vocabulary_json(model_path)
    if text is None:
        return None
    if text not in _vocabularies:
        _vocabularies.clear()
        _vocabularies[text] = native.load().TextVocabulary.from_json(text)
    return _vocabularies[text].unknown_words


_text_models: dict = {}
_nearest: dict = {}


def nearest_captions(prompt: str, model: str = "", k: int = 3) -> list:
    """[(caption, cosine)]: the training captions the model reads the prompt as, best first.

    [] for the empty prompt and for models that list no training captions (then nothing loads torch).
    The model's text encoder stays loaded and answers are cached per prompt, because panels redraw
    often; ValueError (e.g. the model's pretrained encoder is not installed) propagates with its message.
    """
    path = resolved_model_path(model)
    if not prompt.strip() or not vocabulary.lists_training_captions(path):
        return []
    key = (path, os.path.getmtime(path))
    if (key, prompt, k) not in _nearest:
        if key not in _text_models:
            _text_models.clear()
            _nearest.clear()
            _text_models[key] = native.load_engine().TextModel(path)
        _nearest[(key, prompt, k)] = _text_models[key].nearest(prompt, k)
    return _nearest[(key, prompt, k)]


def problems(scene, model: str = "") -> list:
    """Everything wrong with (errors) or worth knowing about (warnings) the scene's segment list."""
    settings = scene.freetalker
    try:
        unknown = unknown_words_function(resolved_model_path(model))
        ft = native.load()
        gamma_range = (ft.GAMMA_MIN, ft.GAMMA_MAX)
    except native.NativeModuleMissing:
        unknown, gamma_range = None, None
    return segment_rules.validate(props.core_segments(settings), compat.scene_fps(scene), scene.frame_start, unknown,
                                  gamma_range)


def bind_rig(rig, joint_names, ft) -> "retarget.Binding":
    """How `rig` is driven (blender/retarget.py); its problems as a GenerationError."""
    try:
        return retarget.bind(rig, joint_names, ft)
    except retarget.TargetError as e:
        raise GenerationError(str(e)) from None


def gather(scene, steps=None, seed=None, method=None, threads=None, model=None, regenerate=None) -> Request:
    """Reads and checks everything a generation needs; GenerationError with a readable message if anything is off.

    `regenerate` (a position in the segment list): sample only that segment again, against the rig's
    current take (takes.py), keeping every frame outside it and its transitions."""
    settings = scene.freetalker
    sequencer_strips.sync(scene)  # the user's moves in the Sequencer first: generate what they see
    try:
        ft = native.load_engine()
    except native.NativeModuleMissing as e:
        raise GenerationError(str(e)) from None
    joint_names = list(ft.smplx_skeleton().names)
    rig = rig_module.find_rig(scene, joint_names)
    if rig is None:
        raise GenerationError("no SMPL-X rig in the scene: use Add SMPL-X Rig, or choose your character's "
                              "armature as the Rig")
    binding = bind_rig(rig, joint_names, ft)  # SMPL-X names, else a bone map to retarget through
    unmapped = bone_map.missing_joints(joint_names, binding.bones)
    model_path = resolved_model_path(model or "")
    if os.path.isdir(model_path):
        raise GenerationError(f'model file "{model_path}" is a folder, not a .ftm model (add-on preferences → Model file)')
    if not os.path.isfile(model_path):
        raise GenerationError(f'model file "{model_path}" not found (add-on preferences → Model file)')
    found = problems(scene, model or "")
    blocking = segment_rules.errors(found)
    if blocking:
        more = f" (and {len(blocking) - 3} more)" if len(blocking) > 3 else ""
        raise GenerationError("; ".join(str(p) for p in blocking[:3]) + more)
    fps = compat.scene_fps(scene)
    segments = props.core_segments(settings)
    marked = [(segment, item) for segment, item in zip(segments, settings.segments)
              if item.use_arrive and item.arrive_target is not None]
    if marked:
        bpy.context.view_layer.update()  # objects a script just moved have their matrix_world only after this
    for segment, item in marked:  # the mark object, where the rig's body would be over it
        segment.arrive = retarget.mark(rig, binding, ft, item.arrive_target, item.use_arrive_facing)
    request_timeline = timeline.build_timeline(segments, fps, scene.frame_start,
                                               settings.seed if seed is None else seed)
    if settings.keep_keys and len(settings.pose_keys):
        request_timeline["keys"] = pose_keys.timeline_keys([(k.frame, k.data) for k in settings.pose_keys],
                                                           scene.frame_start)
    try:
        ft.load_timeline(request_timeline)  # the native checks too, so nothing reaches generate() unchecked
    except (ValueError, OSError) as e:  # OSError: a missing or unreadable file (FileNotFoundError, PermissionError)
        raise GenerationError(str(e)) from None
    warnings = [str(p) for p in found if p.severity == "warning"]
    no_sound = sequencer_strips.audio_warning(segments)
    if no_sound:
        warnings.append(no_sound)
    if unmapped:
        listed = ", ".join(unmapped[:4]) + (", …" if len(unmapped) > 4 else "")
        warnings.append(f'the rig "{rig.name}" has no bones for {len(unmapped)} SMPL-X joints ({listed}): '
                        "they are not animated")
    base = None
    if regenerate is not None:
        base = _take_to_regenerate(rig, regenerate, len(segments))
    sampling = _sampling(settings, model_path, steps, method)
    style = gesture_styles.sampling_options(settings.gestures, sampling.smoothing)
    return Request(
        base=base, regenerate=None if regenerate is None else [int(regenerate)],
        timeline=request_timeline, segments=segments, origin_frame=scene.frame_start, fps=fps, model=sampling.model,
        steps=sampling.steps, method=sampling.method, eta=sampling.eta, smoothing=style.smoothing,
        speech_guidance=style.speech_guidance, speech_smoothing=style.speech_smoothing, foot_planting=bool(settings.plant_feet),
        seed=int(settings.seed if seed is None else seed),
        threads=int(settings.threads if threads is None else threads),
        rig_name=rig.name, warnings=warnings)


def _sampling(settings, model_path: str, steps, method) -> "sampling_presets.Sampling":
    """The Steps preset's model, steps and sampler; steps or a method given by the caller (the headless
    CLI's --steps / --method) run the resolved model as asked."""
    if steps is None and method is None:
        return sampling_presets.choose(settings.steps_preset, model_path, settings.method.lower(), settings.custom_steps,
                                       native.load().default_model_path())
    return sampling_presets.Sampling(model_path, int(steps if steps is not None else props.steps(settings)),
                                     (method or settings.method).lower(), False)


def _take_to_regenerate(rig, position: int, count: int) -> dict:
    if not 0 <= position < count:
        raise GenerationError(f"segment {position + 1} is not in the list (it has {count})")
    base = takes.result_of(compat.current_action(rig))
    if base is None:
        raise GenerationError(f'"{rig.name}" has no take of this Blender session to regenerate a segment of: '
                              "Generate the talk first (takes are kept while Blender runs)")
    return base


def run(request: Request, progress=None, cancel=None) -> dict:
    """The native generation. Touches no bpy, so it may run on a worker thread (the GIL is released)."""
    ft = sys.modules["freetalker"]
    try:
        return ft.generate(request.timeline, model=request.model, steps=request.steps, method=request.method,
                           eta=request.eta, smoothing=request.smoothing, speech_guidance=request.speech_guidance,
                           speech_smoothing=request.speech_smoothing,
                           foot_planting=request.foot_planting, seed=request.seed,
                           threads=request.threads, progress=progress, cancel=cancel, base=request.base,
                           regenerate=request.regenerate)
    except (ValueError, OSError, RuntimeError) as e:  # OSError: a missing or unreadable model or audio file
        raise GenerationError(str(e)) from None


def action_name() -> str:
    return "FreeTalker " + datetime.datetime.now().strftime("%Y-%m-%d %H:%M:%S")


def apply(scene, request: Request, result: dict, warn=None):
    """Writes `result` as a new action on the request's rig (also as its own NLA track), marks transitions.

    The segments' strips are already in place (gather() synced them); `warn` is kept for callers."""
    rig = scene.objects.get(request.rig_name)
    if rig is None or rig.type != "ARMATURE":
        raise GenerationError(f'the rig "{request.rig_name}" is no longer in the scene')
    ft = native.load()
    joint_names = list(ft.smplx_skeleton().names)
    binding = bind_rig(rig, joint_names, ft)
    mapping = binding.bones

    rotations, translation = result["rotations"], result["translation"]
    fps = compat.scene_fps(scene)
    if abs(float(result["fps"]) - fps) > 1e-6:  # the scene's fps changed while it ran: resample, never decimate
        rotations, translation = resample.resample(rotations, translation, float(result["fps"]), fps)
    frames = keyframe_arrays.key_frames(request.origin_frame, len(rotations))
    if binding.retargets:
        channels = retarget.channels(rig, binding, ft, rotations, translation, frames)
    else:
        rest = rig_module.bone_rest_quaternions(rig, mapping)
        skeleton_rest = rig_module.skeleton_layout(ft)[2]
        pose = rig_pose.pose_rotations(rotations, rest)
        locations = rig_pose.pelvis_locations(translation, rest[0], rig_module.rig_scale(rig, mapping, skeleton_rest))
        channels = keyframe_arrays.pose_channels(frames, mapping, pose, mapping[0], locations)
    transitions = timeline.transition_regions(result["report"].get("transitions", []), fps, request.origin_frame)

    saved_timeline = timeline_sync.snapshot(scene)
    previous, previous_slot = compat.current_action(rig), compat.current_slot(rig)
    previous_fake_user = previous.use_fake_user if previous is not None else None
    modes = {b.name: b.rotation_mode for b in rig.pose.bones}
    settings, previous_report = scene.freetalker, scene.freetalker.last_report
    action = track = None
    try:
        action, slot = keyframes.write_action(rig, action_name(), channels)
        action["freetalker"] = json.dumps(dict(_take_info(request, result, transitions, len(frames)),
                                               bone_map=binding.map_name))
        if previous is not None:
            previous.use_fake_user = True  # earlier takes survive with a fake user, as the issue asks
        compat.assign_action(rig, action, slot)
        track = add_take_track(rig, action, slot, request.origin_frame)
        takes.remember(action, result)
        for name in mapping:
            if name is not None:
                rig.pose.bones[name].rotation_mode = "QUATERNION"
        settings.last_report = summary(request, result, len(frames), len(transitions))
        if binding.retargets:
            settings.last_report += f"; retargeted with the {binding.map_name} bone map"
        timeline_sync.mark_transitions(scene, transitions)  # last: the earlier take's regions go only on success
    except Exception as e:
        timeline_sync.restore(scene, saved_timeline)
        if track is not None:
            rig.animation_data.nla_tracks.remove(track)
        if rig.animation_data is not None:
            compat.assign_action(rig, previous, previous_slot)
            if previous is None:
                rig.animation_data_clear()
        if previous is not None:
            previous.use_fake_user = previous_fake_user
        for name, mode in modes.items():
            rig.pose.bones[name].rotation_mode = mode
        settings.last_report = previous_report
        if action is not None:
            bpy.data.actions.remove(action)
        raise GenerationError(f'could not write the motion onto "{rig.name}": {e}') from None
    return action


def add_take_track(rig, action, slot, first_frame):
    """One NLA track per take, muted: the active action plays as before; unmute or solo tracks to
    compare takes, or blend them by hand."""
    track = rig.animation_data.nla_tracks.new()
    track.name = action.name
    compat.new_nla_strip(track, action.name, int(first_frame), action, slot)
    track.mute = True
    return track


def _take_info(request, result, transitions, frames) -> dict:
    report = result.get("report", {})
    return {"steps": request.steps, "method": request.method, "eta": request.eta, "smoothing": request.smoothing,
            "speech_guidance": request.speech_guidance, "speech_smoothing": request.speech_smoothing,
            "foot_planting": request.foot_planting, "seed": request.seed,
            "model": request.model,
            "fps": request.fps, "first_frame": request.origin_frame, "frames": frames,
            "transitions": [[t[0], t[1]] for t in transitions], "notes": report.get("notes", []),
            "regenerated": [i + 1 for i in request.regenerate or []],
            "model_card": report.get("model_card", {})}


def summary(request, result, frames, transitions) -> str:
    report = result.get("report", {})
    unknown = sorted({w for s in report.get("segments", []) for w in s.get("unknown_words", [])})
    seconds = report.get("seconds", {}).get("total")
    text = (f"{frames} frames ({frames / request.fps:.1f} s) at {request.fps:g} fps, {request.steps} steps "
            f"{request.method.upper()}{f' η {request.eta:g}' if request.eta else ''}"
            f"{f', smoothing {request.smoothing:g}' if request.smoothing else ''}"
            f"{f', speech guidance {request.speech_guidance:g}' if request.speech_guidance != 1 else ''}"
            f"{f', speech smoothing {request.speech_smoothing:g}' if request.speech_smoothing else ''}"
            f"{'' if request.foot_planting else ', feet not planted'}, "
            f"seed {request.seed}, {transitions} transitions")
    if seconds is not None:
        text += f", {seconds:.1f} s"
    if request.regenerate:
        text += "; regenerated segment " + ", ".join(str(i + 1) for i in request.regenerate)
    if unknown:
        text += "; unknown words: " + ", ".join(unknown)
    return text


def generate_now(scene, progress=None, cancel=None, warn=None, **overrides):
    """gather → run → apply, synchronously; returns the new action. Raises GenerationError or KeyboardInterrupt.

    `warn(text)` receives each warning (unknown words, idle segments, unmapped joints) before generating.
    """
    request = gather(scene, **overrides)
    for warning in request.warnings if warn is not None else ():
        warn(warning)
    result = run(request, progress=progress, cancel=cancel)
    if cancel is not None and cancel.is_set():
        raise KeyboardInterrupt
    return apply(scene, request, result, warn)
