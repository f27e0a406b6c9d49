"""Blender version differences, all in one place (Blender 3.4 → 5.x).

- Actions: before 4.4 an action owns its F-curves (`action.fcurves`, `action.groups`). 4.4 added
  slotted (layered) actions, where F-curves live in a channelbag for a slot of a keyframe strip;
  the legacy `Action.fcurves` only reaches the first slot and is gone in 5.0.
- Sequencer: `sequence_editor.sequences` became `strips` in 4.4 (the old name is gone in 5.0), and
  `new_effect()` takes a `length` instead of a `frame_end` in 5.0.
- NLA: from 4.4 an NLA strip plays one slot of its (slotted) action, `NlaStrip.action_slot`.
- Eevee's engine id was BLENDER_EEVEE_NEXT from 4.2 to 4.x and is BLENDER_EEVEE before and after.
- Render output: 5.0 added `image_settings.media_type`; FFMPEG is only offered once it is VIDEO.
- Audio: a Blender built without Audaspace (PyPI's bpy 4.2 wheel) cannot make sound strips or mix
  sound into movies; `has_audio()` says so from the build options, not from the version number.
- Blender as a Python module (`has_executable()` is False) has no command line or window, and its
  teardown at exit is fragile (docs/ADDON.md, "Blender versions"): the places that work around it
  (__init__.py, props.py, cli.py) ask this module.

Tested on Debian's Blender 3.4 and on PyPI's bpy 4.2 LTS, 4.5 LTS and 5.0 (tests/blender/run_blender_tests.sh).
"""
from __future__ import annotations

import bpy


def has_slotted_actions() -> bool:
    # 4.2/4.3 carry an experimental, differently shaped layered-action API; 4.4 made slots the real one.
    return bpy.app.version >= (4, 4, 0)


class ChannelWriter:
    """Creates grouped F-curves in an action, whichever action API this Blender has."""

    def __init__(self, fcurves, groups, legacy: bool):
        self._fcurves, self._groups, self._legacy = fcurves, groups, legacy
        self._group_by_name = {}

    def new_fcurve(self, data_path: str, index: int, group: str):
        if self._legacy:
            return self._fcurves.new(data_path, index=index, action_group=group)
        fcurve = self._fcurves.new(data_path, index=index)
        if group not in self._group_by_name:
            self._group_by_name[group] = self._groups.new(group)
        fcurve.group = self._group_by_name[group]
        return fcurve


def new_object_action(obj, name: str):
    """A new, empty action for `obj` → (action, slot or None, ChannelWriter). Not yet assigned."""
    action = bpy.data.actions.new(name)
    if not has_slotted_actions():
        action.id_root = "OBJECT"
        return action, None, ChannelWriter(action.fcurves, action.groups, legacy=True)
    slot = action.slots.new(id_type="OBJECT", name=obj.name)
    from bpy_extras import anim_utils
    if hasattr(anim_utils, "action_ensure_channelbag_for_slot"):  # 5.0+
        channelbag = anim_utils.action_ensure_channelbag_for_slot(action, slot)
    else:  # 4.4, 4.5: the layer and its keyframe strip by hand
        strip = action.layers.new("Layer").strips.new(type="KEYFRAME")
        channelbag = strip.channelbag(slot, ensure=True)
    return action, slot, ChannelWriter(channelbag.fcurves, channelbag.groups, legacy=False)


def assign_action(obj, action, slot=None):
    if obj.animation_data is None:
        obj.animation_data_create()
    obj.animation_data.action = action
    if slot is not None and hasattr(obj.animation_data, "action_slot"):
        obj.animation_data.action_slot = slot


def current_action(obj):
    return obj.animation_data.action if obj.animation_data else None


def current_slot(obj):
    if obj.animation_data is None:
        return None
    return getattr(obj.animation_data, "action_slot", None)


def action_fcurves(action, slot=None) -> list:
    """The F-curves of `action` that animate `slot` (all of them on Blender < 4.4)."""
    if not has_slotted_actions():
        return list(action.fcurves)
    curves = []
    for layer in action.layers:
        for strip in layer.strips:
            for bag in getattr(strip, "channelbags", []):
                if slot is None or bag.slot_handle == slot.handle:
                    curves.extend(bag.fcurves)
    return curves


def strips(scene, create: bool = False):
    """The scene's top-level sequencer strips collection (None without a sequence editor unless create)."""
    if scene.sequence_editor is None:
        if not create:
            return None
        scene.sequence_editor_create()
    editor = scene.sequence_editor
    return editor.strips if hasattr(editor, "strips") else editor.sequences


def all_strips(scene) -> list:
    if scene.sequence_editor is None:
        return []
    editor = scene.sequence_editor
    return list(editor.strips_all if hasattr(editor, "strips_all") else editor.sequences_all)


def new_effect_strip(collection, name: str, kind: str, channel: int, start: int, end: int):
    """A new effect strip without inputs (TEXT, COLOR) covering the frames [start, end)."""
    parameters = {p.identifier for p in collection.bl_rna.functions["new_effect"].parameters}
    span = {"frame_end": end} if "frame_end" in parameters else {"length": end - start}  # 5.0: length
    return collection.new_effect(name=name, type=kind, channel=channel, frame_start=start, **span)


def new_nla_strip(track, name: str, start: int, action, slot=None):
    """An NLA strip playing `action` (its `slot` on 4.4+) from frame `start`."""
    strip = track.strips.new(name, start, action)
    if slot is not None and hasattr(strip, "action_slot"):
        strip.action_slot = slot
    return strip


def active_strip(scene):
    if scene.sequence_editor is None:
        return None
    editor = scene.sequence_editor
    return getattr(editor, "active_strip", None)


def has_executable() -> bool:
    """False under Blender as a Python module (PyPI's bpy): no executable, no command line, no window."""
    return bool(bpy.app.binary_path)


def has_audio() -> bool:
    """Whether this Blender can make sound strips and mix audio (built with Audaspace)."""
    return bool(getattr(bpy.app.build_options, "audaspace", True))


def set_file_format(image_settings, file_format: str):
    """PNG / JPEG / FFMPEG as the render output, whichever way this Blender groups formats."""
    if hasattr(image_settings, "media_type"):  # 5.0+: movies are their own media type
        image_settings.media_type = "VIDEO" if file_format == "FFMPEG" else "IMAGE"
    image_settings.file_format = file_format


def render_engine_id(name: str) -> str:
    """WORKBENCH / EEVEE / CYCLES → this Blender's engine identifier."""
    name = name.upper()
    if name != "EEVEE":
        return "BLENDER_WORKBENCH" if name == "WORKBENCH" else name
    # The engine list is dynamic (RNA's static items hold only the default), so ask by trying the 4.2–4.x id.
    render = bpy.context.scene.render
    current = render.engine
    try:
        render.engine = "BLENDER_EEVEE_NEXT"
        return "BLENDER_EEVEE_NEXT"
    except TypeError:
        return "BLENDER_EEVEE"
    finally:
        render.engine = current


def scene_fps(scene) -> float:
    return scene.render.fps / scene.render.fps_base


def bone_selected(pose_bone) -> bool:
    """Whether a pose bone is selected: on the pose bone from Blender 5.0, on its Bone before."""
    return pose_bone.select if hasattr(pose_bone, "select") else pose_bone.bone.select


def select_bone(pose_bone, selected: bool):
    if hasattr(pose_bone, "select"):
        pose_bone.select = selected
    else:
        pose_bone.bone.select = selected
