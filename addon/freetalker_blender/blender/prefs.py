"""Add-on preferences: the model file and where the native module lives (per user, not per .blend)."""
import bpy
from bpy.props import StringProperty

ADDON_ID = __package__.rpartition(".")[0]  # "freetalker_blender", or "bl_ext.<repo>.freetalker" as an extension


class FREETALKER_AP_preferences(bpy.types.AddonPreferences):
    bl_idname = ADDON_ID

    model_path: StringProperty(
        name="Model file", subtype="FILE_PATH",
        description="FreeTalker model (.ftm) to generate with; empty = the bundled default model")
    native_path: StringProperty(
        name="Native module folder", subtype="DIR_PATH",
        description="Folder holding the freetalker Python package (for a development install, the repository's "
                    "build/python); empty = the copy bundled with the add-on")

    def draw(self, context):
        layout = self.layout
        layout.prop(self, "model_path")
        layout.prop(self, "native_path")


class _Defaults:
    model_path = ""
    native_path = ""


def get():
    """The preferences, or their defaults when the add-on was registered without addon_utils (scripts, tests)."""
    addon = bpy.context.preferences.addons.get(ADDON_ID)
    return addon.preferences if addon is not None and addon.preferences is not None else _Defaults()


classes = (FREETALKER_AP_preferences,)

register, unregister = bpy.utils.register_classes_factory(classes)
