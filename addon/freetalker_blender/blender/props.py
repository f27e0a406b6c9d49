"""Scene data: the segment list and generation settings, saved in the .blend and undoable (anchors.md B3)."""
import bpy
from bpy.props import (BoolProperty, CollectionProperty, EnumProperty, FloatProperty, IntProperty, PointerProperty,
                       StringProperty)

from ..core.segments import Segment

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

    def to_core(self) -> Segment:
        return Segment(self.start_frame, self.end_frame, self.text, bpy.path.abspath(self.audio) if self.audio else "",
                       self.audio_offset, self.gamma, self.seed if self.use_seed else None)

    def copy_from(self, other):
        for key in ("start_frame", "end_frame", "text", "audio", "audio_offset", "gamma", "use_seed", "seed"):
            setattr(self, key, getattr(other, key))


def _is_armature(_self, obj):
    return obj.type == "ARMATURE"


class FREETALKER_PG_settings(bpy.types.PropertyGroup):
    segments: CollectionProperty(type=FREETALKER_PG_segment)
    active_segment: IntProperty(name="Active segment", default=0)
    target: PointerProperty(type=bpy.types.Object, name="Rig", poll=_is_armature,
                            description="Armature with SMPL-X bone names that receives the motion")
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

    @property
    def steps(self) -> int:
        return STEP_PRESETS.get(self.steps_preset, self.custom_steps)

    def core_segments(self) -> list:
        return [s.to_core() for s in self.segments]


classes = (FREETALKER_PG_segment, FREETALKER_PG_settings)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)
    bpy.types.Scene.freetalker = PointerProperty(type=FREETALKER_PG_settings, options={"HIDDEN"})


def unregister():
    del bpy.types.Scene.freetalker
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
