#!/usr/bin/env python3
"""Builds the installable add-on: the legacy zip for Blender 3.x, or the extension for Blender 4.2+.

    /usr/bin/python3 tools/build_addon_zip.py               # build-addon/freetalker_blender-<version>.zip
    /usr/bin/python3 tools/build_addon_zip.py --extension   # build-addon/freetalker_blender-<version>-linux_x64.zip
    /usr/bin/python3 tools/build_addon_zip.py --extension --validate build/blender-venvs/bpy-4.2.23/bin/python

Legacy zip (docs/ADDON.md, "Packaging"; Blender 3.x "Install…", 4.2+ "Install legacy add-on"):
    freetalker_blender/                     the add-on exactly as in addon/ (no __pycache__)
    freetalker_blender/vendor/freetalker/   build/python/freetalker: __init__.py + _native/_engine .so
    freetalker_blender/vendor/assets/       assets/skeletons, assets/models (*.ftm + README.md), assets/bone_maps
Extension (flat, the manifest at the top; 4.2+ "Install from Disk"): the add-on, vendor/assets/, and
wheels/freetalker-<version>-cp311-cp311-linux_x86_64.whl, the native package as a platform wheel that
Blender installs into its extensions' site-packages; the manifest gains the `wheels` entry.
--validate runs Blender's own checker on the result (`blender --command extension validate`, or the
same code inside a Python with the bpy module).
The .so files are built for one CPython (cp311) and link this machine's system libraries (libtorch,
libsndfile, …): the add-on runs where those are installed, e.g. Debian 12 after ./setup.sh.
"""
import argparse
import ast
import base64
import hashlib
import os
import re
import subprocess
import sys
import sysconfig
import zipfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), ".."))
ADDON = os.path.join(ROOT, "addon", "freetalker_blender")
MANIFEST = "blender_manifest.toml"
PACKAGE = "freetalker"
ASSETS = (("skeletons", lambda n: True), ("models", lambda n: n.endswith((".ftm", ".md"))),
          ("bone_maps", lambda n: n.endswith((".txt", ".md"))))  # retargeting onto users' rigs
# Blender's extension checker, inside a Python with bpy (the module has no `--command` line).
BPY_VALIDATE = ("import sys, bpy\nfrom bl_pkg.bl_extension_cli import cli_extension_handler\n"
                "sys.exit(cli_extension_handler(['validate', sys.argv[1]]))\n")


def assigned_literal(path: str, name: str):
    """The literal value of a top-level `name = …` in a Python file."""
    with open(path, encoding="utf-8") as f:
        tree = ast.parse(f.read())
    for node in tree.body:
        if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == name:
            return ast.literal_eval(node.value)
    raise SystemExit(f"build_addon_zip: no {name} in {path}")


def files_under(folder, keep=lambda name: True):
    for dirpath, dirnames, filenames in os.walk(folder):
        dirnames[:] = sorted(d for d in dirnames if d not in ("__pycache__", "vendor", "wheels")
                             and not d.startswith("."))
        for name in sorted(filenames):
            if not name.endswith(".pyc") and not name.startswith(".") and keep(name):
                path = os.path.join(dirpath, name)
                yield path, os.path.relpath(path, folder)


def native_package(build: str) -> str:
    package = os.path.join(os.path.abspath(build), "python", PACKAGE)
    binaries = [n for n in os.listdir(package) if n.endswith(".so")] if os.path.isdir(package) else []
    if not {"_native", "_engine"} <= {n.split(".")[0] for n in binaries}:
        raise SystemExit(f"build_addon_zip: {package} lacks _native/_engine modules; build first (./setup.sh)")
    return package


def wheel_tag(package: str) -> str:
    """cp311-cp311-linux_x86_64: the CPython the .so files were built for, and this machine's platform."""
    found = {m.group(1) for n in os.listdir(package) if (m := re.search(r"\.cpython-(\d+)-", n))}
    if len(found) != 1:
        raise SystemExit(f"build_addon_zip: {package}: expected .so files for one CPython, found {sorted(found)}")
    python = "cp" + found.pop()
    return f"{python}-{python}-{sysconfig.get_platform().replace('-', '_').replace('.', '_')}"


def write_wheel(package: str, out_dir: str) -> str:
    """The native package as a platform wheel (files + dist-info with WHEEL, METADATA and RECORD)."""
    version, tag = assigned_literal(os.path.join(package, "__init__.py"), "__version__"), wheel_tag(package)
    path = os.path.join(out_dir, f"{PACKAGE}-{version}-{tag}.whl")
    info = f"{PACKAGE}-{version}.dist-info"
    python = tag.split("-")[0][2:]
    generated = {
        f"{info}/WHEEL": (f"Wheel-Version: 1.0\nGenerator: tools/build_addon_zip.py\nRoot-Is-Purelib: false\n"
                          f"Tag: {tag}\n"),
        f"{info}/METADATA": (f"Metadata-Version: 2.1\nName: {PACKAGE}\nVersion: {version}\nRequires-Python: "
                             f"=={python[0]}.{python[1:]}.*\nSummary: FreeTalker's native module, for the Blender "
                             "add-on (links the system's libtorch and audio libraries)\n"),
    }
    record = []
    os.makedirs(out_dir, exist_ok=True)
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as z:
        entries = [(f"{PACKAGE}/{rel}", open(src, "rb").read())
                   for src, rel in files_under(package, keep=lambda n: n.endswith((".py", ".pyi", ".so")))]
        entries += [(name, text.encode()) for name, text in generated.items()]
        for name, data in entries:
            z.writestr(name, data)
            digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
            record.append(f"{name},sha256={digest},{len(data)}")
        record.append(f"{info}/RECORD,,")
        z.writestr(f"{info}/RECORD", "\n".join(record) + "\n")
    return path


def extension_manifest(wheel_name: str) -> str:
    """The add-on's manifest with the wheel listed (top-level keys go before the first [table])."""
    with open(os.path.join(ADDON, MANIFEST), encoding="utf-8") as f:
        text = f.read()
    table = text.index("\n[")
    return text[:table] + f'\nwheels = ["./wheels/{wheel_name}"]\n' + text[table:]


def write_addon(z, prefix: str, skip=()):
    for path, rel in files_under(ADDON):
        if rel not in skip:
            z.write(path, prefix + rel)


def write_assets(z, prefix: str):
    for sub, keep in ASSETS:
        for path, rel in files_under(os.path.join(ROOT, "assets", sub), keep):
            z.write(path, prefix + f"vendor/assets/{sub}/" + rel)


def build_legacy(package: str, out: str):
    prefix = "freetalker_blender/"
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        write_addon(z, prefix)
        for path, rel in files_under(package, keep=lambda n: n == "__init__.py" or n.endswith(".so")):
            z.write(path, prefix + f"vendor/{PACKAGE}/" + rel)
        write_assets(z, prefix)
        z.writestr(prefix + "vendor/README.md",
                   "Vendored by tools/build_addon_zip.py: the native freetalker package (built for CPython "
                   f"{sys.version_info.major}.{sys.version_info.minor}, linking the system's libtorch and audio "
                   "libraries) and its assets. The add-on points FREETALKER_ASSETS here.\n")


def build_extension(package: str, out: str):
    wheel = write_wheel(package, os.path.join(os.path.dirname(out), "wheels"))
    with zipfile.ZipFile(out, "w", zipfile.ZIP_DEFLATED) as z:
        write_addon(z, "", skip=(MANIFEST,))
        z.writestr(MANIFEST, extension_manifest(os.path.basename(wheel)))
        z.write(wheel, "wheels/" + os.path.basename(wheel))
        write_assets(z, "")
        z.writestr("vendor/README.md", "Vendored by tools/build_addon_zip.py: the skeleton and model files the "
                                       "native module reads; the add-on points FREETALKER_ASSETS here.\n")


def validate(blender: str, zip_path: str) -> int:
    """Blender's own extension checker: a Blender executable's `--command`, or bpy inside a Python."""
    is_python = os.path.basename(blender).startswith("python")
    command = ([blender, "-c", BPY_VALIDATE, zip_path] if is_python
               else [blender, "--factory-startup", "--command", "extension", "validate", zip_path])
    done = subprocess.run(command, capture_output=True, text=True)
    print("\n".join(line for line in (done.stdout + done.stderr).splitlines() if line.strip()))
    return done.returncode


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("--build", default=os.path.join(ROOT, os.environ.get("FT_BUILD_DIR", "build")),
                   help="CMake build folder holding python/freetalker (default: build)")
    p.add_argument("--out", help="zip to write (default: build-addon/freetalker_blender-<version>[-linux_x64].zip)")
    p.add_argument("--extension", action="store_true", help="the Blender 4.2+ extension (flat, with a wheel)")
    p.add_argument("--validate", metavar="BLENDER", help="check the extension with this Blender 4.2+ executable, "
                                                          "or a Python that has its bpy module")
    args = p.parse_args(argv)
    package = native_package(args.build)
    version = ".".join(map(str, assigned_literal(os.path.join(ADDON, "__init__.py"), "bl_info")["version"]))
    suffix = "-linux_x64" if args.extension else ""
    out = os.path.abspath(args.out or os.path.join(ROOT, "build-addon", f"freetalker_blender-{version}{suffix}.zip"))
    os.makedirs(os.path.dirname(out), exist_ok=True)
    (build_extension if args.extension else build_legacy)(package, out)
    with zipfile.ZipFile(out) as z:
        count = len(z.namelist())
    print(f"build_addon_zip: wrote {out} ({count} files, {os.path.getsize(out) / 1e6:.1f} MB, version {version})")
    if args.validate:
        return validate(args.validate, out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
