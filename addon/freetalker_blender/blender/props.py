"""Scene data: the segment list and generation settings, saved in the .blend and undoable (anchors.md B3)."""
import bpy
from bpy.props import (BoolProperty, CollectionProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty,
                       StringProperty)

from ..core.segments import Segment
from . import compat

STEP_PRESETS = {"DRAFT": 50, "FINAL": 1000}


class FREETALKER_PG_segment(bpy.types.PropertyGroup):
    # `name` (inherited) is unused by the add-on; the list shows the text or the audio file instead.
    start_frame: IntProperty(name="Start", description="First scene frame of the segment")
    end_frame: IntProperty(name="End", description="Scene frame where the segment ends (exclusive)")
    text: StringProperty(name="Text", description='What the speaker does, e.g. "walks to the podium and waves"')
    audio: StringProperty(name="Audio", subtype="FILE_PATH", description="Speech for this segment (any WAV/FLAC/OGG)")
    audio_offset: FloatProperty(name="Audio offset", min=0.0, unit="TIME_ABSOLUTE", precision=2,
                                description="Seconds into the audio file where this segment's speech starts")
    gamma: FloatProperty(name="γ", soft_min=0.0, soft_max=2.0, default=1.0,  # limits: ft.GAMMA_MIN/MAX, in problems()
                         description="How strongly the text steers the motion: 0 = speech only, 1 = text fully")
    use_seed: BoolProperty(name="Own seed", description="Give this segment its own random seed")
    seed: IntProperty(name="Seed", min=0)
    # Stable identity, also on the segment's Sequencer strips (sequencer_strips.py); "" until first shown.
    uid: StringProperty(name="Id", options={"HIDDEN"})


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
        items=(("DRAFT", "Draft (50)", "50 denoising steps: quick previews"),
               ("FINAL", "Final (1000)", "All 1000 steps: the faithful setting for final renders"),
               ("CUSTOM", "Custom", "Choose the number of steps")))
    custom_steps: IntProperty(name="Custom steps", default=100, min=1, max=1000)
    method: EnumProperty(name="Sampler", default="DDPM",
                         items=(("DDPM", "DDPM", "Ancestral sampling on the respaced steps"),
                                ("DDIM", "DDIM", "Deterministic DDIM (η = 0)")))
    default_gamma: FloatProperty(name="Default γ", soft_min=0.0, soft_max=2.0, default=1.0,
                                 description="γ given to new segments")
    seed: IntProperty(name="Seed", min=0, description="Seed of the whole generation (same seed, same motion)")
    threads: IntProperty(name="Threads", min=0, max=256, description="CPU threads for generation (0 = all cores)")
    last_report: StringProperty(name="Last generation", description="What the last successful generation did")


# The property groups hold data only, their behaviour is in functions: Blender 4.2 as a Python module
# (PyPI's bpy) crashes at exit once a PropertyGroup class with Python methods was registered.
def segment_to_core(item) -> Segment:
    return Segment(item.start_frame, item.end_frame, item.text, bpy.path.abspath(item.audio) if item.audio else "",
                   item.audio_offset, item.gamma, item.seed if item.use_seed else None)


def copy_segment(target, source):
    for key in ("start_frame", "end_frame", "text", "audio", "audio_offset", "gamma", "use_seed", "seed"):
        setattr(target, key, getattr(source, key))


def steps(settings) -> int:
    return STEP_PRESETS.get(settings.steps_preset, settings.custom_steps)


def core_segments(settings) -> list:
    return [segment_to_core(s) for s in settings.segments]


classes = (FREETALKER_PG_segment, FREETALKER_PG_settings)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.freetalker = PointerProperty(type=FREETALKER_PG_settings, options={"HIDDEN"})


def unregister():
    del bpy.types.Scene.freetalker
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
