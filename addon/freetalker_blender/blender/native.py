"""Loads the native `freetalker` package lazily, on first use, never in register().

Search order and the packaging story are in core/native_paths.py and docs/ADDON.md. A copy vendored
into the add-on zip also brings its assets (skeleton, default model), so FREETALKER_ASSETS is pointed
at them before the first call that needs them (the native code reads the variable at call time).
"""
from __future__ import annotations

import importlib
import os
import sys

from ..core import native_paths
from . import prefs


class NativeModuleMissing(RuntimeError):
    pass


def load():
    """The `freetalker` module, importing it (and its torch engine) on the first call."""
    if "freetalker" in sys.modules and hasattr(sys.modules["freetalker"], "generate"):
        return sys.modules["freetalker"]
    preference = prefs.get().native_path
    choice = native_paths.choose(bpy_abspath(preference))
    if choice is not None:
        origin, folder = choice
        if folder not in sys.path:
            sys.path.insert(0, folder)
    # The zip's vendored module, or the extension's wheel (then no folder matched: Blender put the wheel on
    # sys.path), come with their assets in vendor/assets; a module the user pointed at brings its own.
    shipped = choice is None or choice[0] == "bundled"
    if shipped and not os.environ.get("FREETALKER_ASSETS") and os.path.isdir(native_paths.vendored_assets_dir()):
        os.environ["FREETALKER_ASSETS"] = native_paths.vendored_assets_dir()
    try:
        return importlib.import_module("freetalker")
    except ImportError as e:
        looked = "; ".join(f"{o}: {f}" for o, f in native_paths.candidates(bpy_abspath(preference))) or "nowhere"
        raise NativeModuleMissing(
            f"the FreeTalker native module could not be loaded ({e}). Looked in {looked}. Install the add-on "
            "zip or extension built by tools/build_addon_zip.py, or set 'Native module folder' in the add-on "
            "preferences to a folder holding the freetalker package (a repository's build/python).") from None


def load_engine():
    """Import the torch engine on the main thread, so a worker thread never runs the import itself."""
    ft = load()
    importlib.import_module("freetalker._engine")  # loads libtorch
    return ft


def bpy_abspath(path: str) -> str:
    if not path:
        return ""
    import bpy
    return bpy.path.abspath(path)
