"""Scene data: the segment list and generation settings, saved in the .blend and undoable (anchors.md B3)."""
import math

import bpy
from bpy.props import (BoolProperty, CollectionProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty,
                       StringProperty)

from ..core.sampling_presets import DRAFT_STEPS, FINAL_STEPS
from ..core.segments import Segment
from . import compat

STEP_PRESETS = {"DRAFT": DRAFT_STEPS, "FINAL": FINAL_STEPS}


class FREETALKER_PG_segment(bpy.types.PropertyGroup):
    # `name` (inherited) is unused by the add-on; the list shows the text or the audio file instead.
    start_frame: IntProperty(name="Start", description="First scene frame of the segment")
    end_frame: IntProperty(name="End", description="Scene frame where the segment ends (exclusive)")
    text: StringProperty(name="Text", description='What the speaker does, e.g. "walks to the podium and waves"')
    audio: StringProperty(name="Audio", subtype="FILE_PATH", description="Speech for this segment (any WAV/FLAC/OGG)")
    audio_offset: FloatProperty(name="Audio offset", min=0.0, unit="TIME_ABSOLUTE", precision=2,
                                description="Seconds into the audio file where this segment's speech starts")
    # default: ft.DEFAULT_GAMMA (a test checks they agree); limits: ft.GAMMA_MIN/MAX, in problems()
    gamma: FloatProperty(name="γ", soft_min=0.0, soft_max=4.0, default=2.5,
                         description="How strongly the text steers the motion: 0 = speech only, 1 = text "
                                     "fully, above 1 stronger (2.5: docs/MODEL.md)")
    use_seed: BoolProperty(name="Own seed", description="Give this segment its own random seed")
    seed: IntProperty(name="Seed", min=0)
    # Walk to a mark (docs/TIMELINE.md): an object in the scene, or a point typed in.
    use_arrive: BoolProperty(name="Walk to a mark", description="The root should arrive at a mark by the segment's end")
    arrive_target: PointerProperty(type=bpy.types.Object, name="Mark",
                                   description="Object to walk to (its position; with Face Its Front, its −Y "
                                               "axis, the way Blender characters face). Empty: the point below")
    arrive_x: FloatProperty(name="X", unit="LENGTH", description="Metres to the body's left (FreeTalker +X)")
    arrive_z: FloatProperty(name="Ahead", unit="LENGTH", default=2.0, description="Metres ahead (FreeTalker +Z)")
    arrive_in: EnumProperty(name="Measured from", default="SEGMENT",
                            items=(("SEGMENT", "Segment start", "From where and as the body stands at the segment's start"),
                                   ("TALK", "Talk start", "From where and as the body stands at the talk's first frame")))
    use_arrive_facing: BoolProperty(name="Face", description="Also arrive facing a direction (with a mark object: its front)")
    arrive_facing: FloatProperty(name="Facing", subtype="ANGLE", soft_min=-3.14159, soft_max=3.14159,
                                 description="Heading at the end, turned left from the start's (typed marks)")
    # Stable identity, also on the segment's Sequencer strips (sequencer_strips.py); "" until first shown.
    uid: StringProperty(name="Id", options={"HIDDEN"})


class FREETALKER_PG_pose_key(bpy.types.PropertyGroup):
    """A pose kept by Keep This Pose (blender/ops_pose_keys.py)."""
    frame: IntProperty(name="Frame", description="Scene frame the pose is kept at")
    data: StringProperty(name="Pose", options={"HIDDEN"},
                         description="The key as the timeline's keys hold it (SMPL-X rotations, translation)")


def _is_armature(_self, obj):
    return obj.type == "ARMATURE"


# The armature filter only serves the Rig picker in the UI. Blender as a Python module has no UI, and
# bpy 4.2's teardown crashes at exit once a Python poll function was registered (even if unregistered).
_TARGET_FILTER = {"poll": _is_armature} if compat.has_executable() else {}


class FREETALKER_PG_settings(bpy.types.PropertyGroup):
    segments: CollectionProperty(type=FREETALKER_PG_segment)
    active_segment: IntProperty(name="Active segment", default=0)
    target: PointerProperty(type=bpy.types.Object, name="Rig", **_TARGET_FILTER,
                            description="Armature that receives the motion: SMPL-X bone names, or any humanoid rig "
                                        "retargeted through a bone map (Mixamo, Rigify, Unreal, BVH, your own)")
    steps_preset: EnumProperty(
        name="Steps", default="DRAFT",
        items=(("DRAFT", "Draft", "Quick previews: the few steps the model's card names (the bundled model: 10 DDIM), "
                                     "else 50 steps (docs/ADDON.md)"),
               ("FINAL", "Final (1000)", "All 1000 steps: the faithful setting for final renders"),
               ("CUSTOM", "Custom", "Choose the number of steps")))
    custom_steps: IntProperty(name="Custom steps", default=100, min=1, max=1000)
    method: EnumProperty(name="Sampler", default="DDPM",
                         items=(("DDPM", "DDPM", "Ancestral sampling on the respaced steps"),
                                ("DDIM", "DDIM", "Deterministic DDIM (η = 0)")))
    gestures: EnumProperty(
        name="Gestures", default="LIVELY",   # core/gesture_styles.DEFAULT
        items=(("AS_TRAINED", "As trained", "Speech drives the motion as the model learnt it: smaller, rougher "
                                            "gestures (no speech guidance, no smoothing)"),
               ("LIVELY", "Lively", "Stronger speech gestures with their jitter smoothed off, on the frames with "
                                    "speech only (speech guidance 3, speech smoothing 1.6; docs/CONDITIONS.md)")))
    plant_feet: BoolProperty(name="Plant Feet", default=True,
                             description="A foot on the floor stays put and the body moves over it (off: the "
                                         "model's own root path, whose feet glide; docs/MODEL.md)")
    default_gamma: FloatProperty(name="Default γ", soft_min=0.0, soft_max=4.0, default=2.5,  # ft.DEFAULT_GAMMA
                                 description="γ given to new segments")
    seed: IntProperty(name="Seed", min=0, description="Seed of the whole generation (same seed, same motion)")
    threads: IntProperty(name="Threads", min=0, max=256, description="CPU threads for generation (0 = all cores)")
    last_report: StringProperty(name="Last generation", description="What the last successful generation did")
    pose_keys: CollectionProperty(type=FREETALKER_PG_pose_key)
    keep_keys: BoolProperty(name="Keep My Keys", default=True,
                            description="Generate hits the kept poses at their frames (Keep This Pose)")


# The property groups hold data only, their behaviour is in functions: Blender 4.2 as a Python module
# (PyPI's bpy) crashes at exit once a PropertyGroup class with Python methods was registered.
ARRIVAL_FIELDS = ("use_arrive", "arrive_target", "arrive_x", "arrive_z", "arrive_in", "use_arrive_facing", "arrive_facing")


def typed_arrival(item):
    """The timeline keys of a typed mark (a mark object is resolved against the rig in generate.gather)."""
    if not item.use_arrive:
        return None
    keys = {"arrive": [float(item.arrive_x), float(item.arrive_z)], "arrive_in": item.arrive_in.lower()}
    if item.use_arrive_facing:
        keys["arrive_facing"] = math.degrees(item.arrive_facing)
    return keys


def segment_to_core(item) -> Segment:
    return Segment(item.start_frame, item.end_frame, item.text, bpy.path.abspath(item.audio) if item.audio else "",
                   item.audio_offset, item.gamma, item.seed if item.use_seed else None, typed_arrival(item))


def set_arrival(item, keys):
    """A segment item's mark fields from timeline keys (None = no mark)."""
    item.use_arrive = bool(keys)
    if keys:
        item.arrive_x, item.arrive_z = (float(v) for v in keys["arrive"])
        item.arrive_in = keys.get("arrive_in", "segment").upper()
        item.use_arrive_facing = "arrive_facing" in keys
        item.arrive_facing = math.radians(float(keys.get("arrive_facing", 0.0)))


def copy_segment(target, source):
    for key in ("start_frame", "end_frame", "text", "audio", "audio_offset", "gamma", "use_seed", "seed") + ARRIVAL_FIELDS:
        setattr(target, key, getattr(source, key))


def steps(settings) -> int:
    return STEP_PRESETS.get(settings.steps_preset, settings.custom_steps)


def core_segments(settings) -> list:
    return [segment_to_core(s) for s in settings.segments]


classes = (FREETALKER_PG_segment, FREETALKER_PG_pose_key, FREETALKER_PG_settings)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.freetalker = PointerProperty(type=FREETALKER_PG_settings, options={"HIDDEN"})


def unregister():
    del bpy.types.Scene.freetalker
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
