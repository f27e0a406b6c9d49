"""FreeTalker for Blender: generate a speaker's whole-body SMPL-X motion from a timeline of text and speech.

Layout (docs/ADDON.md): `core/` is bpy-free logic tested by plain pytest; `blender/` is everything
that imports bpy. Blender 3.x reads `bl_info`; 4.2+ reads blender_manifest.toml (same version).
"""

bl_info = {
    "name": "FreeTalker",
    "author": "FreeTalker developers",
    "version": (0, 1, 0),
    "blender": (3, 4, 0),
    "location": "3D Viewport > Sidebar > FreeTalker",
    "description": "Speech- and text-driven whole-body SMPL-X motion (diffusion + DoubleTake) on a timeline",
    "category": "Animation",
}

VERSION = bl_info["version"]

if "bpy" in locals():  # "Reload Scripts": re-import our modules, children before the modules using them
    import importlib
    import sys

    for name in sorted((n for n in sys.modules if n.startswith(__name__ + ".")), key=len, reverse=True):
        importlib.reload(sys.modules[name])

try:
    import bpy  # noqa: F401  (also marks the reload branch above)
except ImportError:  # plain Python (tests/addon_core, pipeline scripts): only core/ is usable
    bpy = None

if bpy is not None:
    from .blender import (bone_map_editor, cli, compat, ops_export, ops_generate, ops_pose_keys, ops_segments, ops_takes,
                          panels, prefs, props, sequencer_strips)

    # The Bone Map panel hangs under the main panel, so it registers after panels.
    _modules = (prefs, props, sequencer_strips, ops_segments, ops_generate, ops_takes, ops_pose_keys, ops_export, panels,
                bone_map_editor, cli)
_registered = []
_exit_hook = []  # holds the unregister hook once it is installed (Blender as a Python module)


def register():
    if _registered:  # already on (a -P script run next to the enabled add-on)
        return
    for module in _modules:
        module.register()
        _registered.append(module)
    if not compat.has_executable() and not _exit_hook:
        # Blender as a Python module (PyPI's bpy) hangs (4.5) or crashes in its own teardown at interpreter
        # exit while Python classes are still registered; atexit runs this before bpy's teardown.
        import atexit
        atexit.register(unregister)
        _exit_hook.append(unregister)


def unregister():
    while _registered:
        _registered.pop().unregister()
