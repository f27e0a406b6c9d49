#!/usr/bin/env python3
"""Builds the installable add-on zip, with the native module and its assets vendored inside.

    /usr/bin/python3 tools/build_addon_zip.py                   # build-addon/freetalker_blender-<version>.zip
    /usr/bin/python3 tools/build_addon_zip.py --build build --out /tmp/ft.zip --extension

Layout (docs/ADDON.md, "Packaging"):
    freetalker_blender/              the add-on exactly as in addon/ (no __pycache__)
    freetalker_blender/vendor/freetalker/   build/python/freetalker: __init__.py + _native/_engine .so
    freetalker_blender/vendor/assets/       assets/skeletons and assets/models (*.ftm + README.md)
The default zip keeps the root folder (Blender 3.x "Install…" and 4.2+ "Install legacy add-on");
--extension writes the flat layout Blender 4.2+ expects for an extension ("Install from Disk").
The .so files are built for one CPython (cp311) and link this machine's system libraries (libtorch,
libsndfile, …): the zip runs where those are installed, e.g. Debian 12 after ./setup.sh.
"""
import argparse
import ast
import os
import sys
import zipfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
ADDON = os.path.join(ROOT, "addon", "freetalker_blender")


def addon_version() -> str:
    with open(os.path.join(ADDON, "__init__.py"), encoding="utf-8") as f:
        tree = ast.parse(f.read())
    for node in tree.body:
        if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "bl_info":
            return ".".join(map(str, ast.literal_eval(node.value)["version"]))
    raise SystemExit("build_addon_zip: no bl_info in the add-on's __init__.py")


def files_under(folder, keep=lambda name: True):
    for dirpath, dirnames, filenames in os.walk(folder):
        dirnames[:] = sorted(d for d in dirnames if d != "__pycache__" and not d.startswith("."))
        for name in sorted(filenames):
            if not name.endswith(".pyc") and not name.startswith(".") and keep(name):
                path = os.path.join(dirpath, name)
                yield path, os.path.relpath(path, folder)


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--build", default=os.path.join(ROOT, os.environ.get("FT_BUILD_DIR", "build")),
                   help="CMake build folder holding python/freetalker (default: build)")
    p.add_argument("--out", help="zip to write (default: build-addon/freetalker_blender-<version>.zip, git-ignored)")
    p.add_argument("--extension", action="store_true", help="flat layout for Blender 4.2+ extensions")
    args = p.parse_args(argv)

    package = os.path.join(os.path.abspath(args.build), "python", "freetalker")
    binaries = [n for n in os.listdir(package) if n.endswith(".so")] if os.path.isdir(package) else []
    if not {"_native", "_engine"} <= {n.split(".")[0] for n in binaries}:
        print(f"build_addon_zip: {package} lacks _native/_engine modules; build first (./setup.sh)", file=sys.stderr)
        return 1
    version = addon_version()
    out = os.path.abspath(args.out or os.path.join(ROOT, "build-addon", f"freetalker_blender-{version}.zip"))
    os.makedirs(os.path.dirname(out), exist_ok=True)
    prefix = "" if args.extension else "freetalker_blender/"
    assets = os.path.join(ROOT, "assets")
    count = 0
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        for path, rel in files_under(ADDON, keep=lambda n: n != "vendor"):
            if rel.split(os.sep)[0] == "vendor":
                continue
            z.write(path, prefix + rel)
            count += 1
        for path, rel in files_under(package, keep=lambda n: n == "__init__.py" or n.endswith(".so")):
            z.write(path, prefix + "vendor/freetalker/" + rel)
            count += 1
        for sub, keep in (("skeletons", lambda n: True), ("models", lambda n: n.endswith((".ftm", ".md")))):
            for path, rel in files_under(os.path.join(assets, sub), keep):
                z.write(path, prefix + f"vendor/assets/{sub}/" + rel)
                count += 1
        z.writestr(prefix + "vendor/README.md",
                   "Vendored by tools/build_addon_zip.py: the native freetalker package (built for CPython "
                   f"{sys.version_info.major}.{sys.version_info.minor}, linking the system's libtorch and audio "
                   "libraries) and its assets. The add-on points FREETALKER_ASSETS here.\n")
        count += 1
    print(f"build_addon_zip: wrote {out} ({count} files, {os.path.getsize(out) / 1e6:.1f} MB, version {version})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
