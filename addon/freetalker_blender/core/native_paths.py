"""Where the add-on looks for the native `freetalker` package and its assets (docs/ADDON.md, "Native module").

In order: the folder named in the add-on preferences, the FREETALKER_PYTHON environment variable,
the copy vendored into the add-on by tools/build_addon_zip.py (`<add-on>/vendor/`), and — for a
developer install that symlinks addon/freetalker_blender into Blender's scripts folder — the
repository's own `build/python`. Each candidate is a folder that CONTAINS the `freetalker` package.
When none holds it, a plain `import freetalker` is tried: the 4.2+ extension ships the package as a
wheel, which Blender installs into its extensions' site-packages, already on sys.path.
"""
from __future__ import annotations

import os


def addon_dir() -> str:
    return os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def vendored_python_dir(root: str = "") -> str:
    return os.path.join(root or addon_dir(), "vendor")


def vendored_assets_dir(root: str = "") -> str:
    return os.path.join(root or addon_dir(), "vendor", "assets")


def repository_python_dir(root: str = ""):
    """`<repo>/build/python` when the add-on folder is (a symlink to) <repo>/addon/freetalker_blender."""
    real = os.path.realpath(root or addon_dir())
    if os.path.basename(os.path.dirname(real)) != "addon":  # an installed copy (zip, extension): no repository
        return ""
    repo = os.path.dirname(os.path.dirname(real))
    return os.path.join(repo, os.environ.get("FT_BUILD_DIR", "build"), "python")


def has_package(folder: str) -> bool:
    return bool(folder) and os.path.isfile(os.path.join(folder, "freetalker", "__init__.py"))


def candidates(preference: str = "", root: str = "") -> list:
    """Folders to try, best first, with where each came from (for the error message)."""
    found = []
    for origin, folder in (("preferences", preference), ("FREETALKER_PYTHON", os.environ.get("FREETALKER_PYTHON", "")),
                           ("bundled", vendored_python_dir(root)), ("repository build", repository_python_dir(root))):
        if folder:
            found.append((origin, os.path.abspath(os.path.expanduser(folder))))
    return found


def choose(preference: str = "", root: str = ""):
    """(origin, folder) of the first candidate holding the package, or None."""
    for origin, folder in candidates(preference, root):
        if has_package(folder):
            return origin, folder
    return None
