"""The takes on the rig: every generation is kept as its own action (with a fake user) and NLA track;
the Generate panel lists them, newest first, and Use Take makes one the rig's active action again, so
an earlier take (before a Regenerate Segment, say) is one click away."""
from __future__ import annotations

import json

import bpy

from . import compat


def rig_takes(rig) -> list:
    """[(action, one-line summary)] of the FreeTalker takes on the rig's NLA tracks, newest first."""
    if rig is None or rig.animation_data is None:
        return []
    found = []
    for track in rig.animation_data.nla_tracks:
        for strip in track.strips:
            action = strip.action
            if action is not None and action.get("freetalker") is not None and action not in [a for a, _ in found]:
                found.append((action, summary(action)))
    return list(reversed(found))


def summary(action) -> str:
    try:
        info = json.loads(action["freetalker"])
    except (TypeError, ValueError):
        return action.name
    when = action.name.split(" ")[-1]  # "FreeTalker 2026-12-18 00:31:02" → its time, to fit the sidebar
    text = f"{when} · seed {info.get('seed')} · {info.get('steps')} steps"
    if info.get("regenerated"):
        text += " · segment " + ", ".join(str(i) for i in info["regenerated"]) + " again"
    return text


class FREETALKER_OT_use_take(bpy.types.Operator):
    """Make this take the rig's active action (the other takes stay, on their NLA tracks)"""
    bl_idname = "freetalker.use_take"
    bl_label = "Use Take"
    bl_options = {"REGISTER", "UNDO"}

    action: bpy.props.StringProperty(name="Take", description="The take's action")

    @classmethod
    def poll(cls, context):
        return context.scene.freetalker.target is not None

    def execute(self, context):
        rig = context.scene.freetalker.target
        action = bpy.data.actions.get(self.action)
        if action is None or action not in [a for a, _ in rig_takes(rig)]:
            self.report({"ERROR"}, f'"{self.action}" is not a take on "{rig.name}"')
            return {"CANCELLED"}
        slot = action.slots[0] if compat.has_slotted_actions() and len(action.slots) else None
        compat.assign_action(rig, action, slot)
        self.report({"INFO"}, f"{rig.name} now plays {action.name}")
        return {"FINISHED"}


def register():
    bpy.utils.register_class(FREETALKER_OT_use_take)


def unregister():
    bpy.utils.unregister_class(FREETALKER_OT_use_take)
