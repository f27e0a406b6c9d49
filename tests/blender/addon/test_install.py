"""Installing the add-on the ways users do, each in a fresh Blender with its own user folders: the legacy
zip (Blender 3.x "Install…", 4.2+ "Install legacy add-on"), the 4.2+ extension (checked first by
Blender's own `extension validate` and `extension build`), and a symlinked development install."""
import os
import subprocess
import sys

import bpy
import pytest

import freetalker_blender
from conftest import ROOT, VERSION, run_blender

BUILD_ZIP = os.path.join(ROOT, "tools", "build_addon_zip.py")
# The installed copy must not find the repository's module through the test process's environment.
FOREIGN = ("PYTHONPATH", "FREETALKER_ASSETS", "FREETALKER_PYTHON")

GENERATE_AND_REPORT = r'''
scene = bpy.context.scene
bpy.ops.freetalker.add_rig()
s = scene.freetalker.segments.add(); s.start_frame, s.end_frame, s.text = 1, 49, "a person waves"
scene.freetalker.steps_preset, scene.freetalker.custom_steps, scene.freetalker.threads = "CUSTOM", 2, 1
assert bpy.ops.freetalker.generate() == {"FINISHED"}
import freetalker
print("NATIVE", freetalker.__file__)
print("ASSETS", os.environ.get("FREETALKER_ASSETS"))
print("FRAMES", scene.freetalker.target.animation_data.action.frame_range[:])
'''
LEGACY_INSTALL = r'''
import os, sys, bpy, addon_utils
bpy.ops.preferences.addon_install(filepath=sys.argv[-1])
addon_utils.enable("freetalker_blender", default_set=True)
''' + GENERATE_AND_REPORT
SYMLINKED = r'''
import os, sys, bpy, addon_utils
addon_utils.enable("freetalker_blender", default_set=True)
''' + GENERATE_AND_REPORT
EXTENSION_INSTALL = r'''
import os, sys, tempfile, zipfile, bpy
from bl_pkg.bl_extension_cli import cli_extension_handler  # what `blender --command extension …` runs
package = sys.argv[-1]
assert cli_extension_handler(["validate", package]) == 0, "extension validate"
source, out = tempfile.mkdtemp(), tempfile.mkdtemp()
zipfile.ZipFile(package).extractall(source)
assert cli_extension_handler(["build", "--source-dir", source, "--output-dir", out]) == 0, "extension build"
print("BUILT", sorted(os.listdir(out)))
done = bpy.ops.extensions.package_install_files(filepath=package, repo="user_default", enable_on_install=True)
assert done == {"FINISHED"}, done
print("ENABLED", [a.module for a in bpy.context.preferences.addons if a.module.endswith("freetalker_blender")])
''' + GENERATE_AND_REPORT


def build(tmp_path, *options):
    zip_path = tmp_path / ("extension.zip" if options else "legacy.zip")
    built = subprocess.run([sys.executable, BUILD_ZIP, "--out", str(zip_path), *options], capture_output=True,
                           text=True)
    assert built.returncode == 0, built.stdout + built.stderr
    return zip_path


def run_script(tmp_path, source, args=(), env=None):
    script = tmp_path / "install_check.py"
    script.write_text(source)
    done = run_blender(script, args, env=env, unset=FOREIGN)
    assert done.returncode == 0, done.stdout[-2000:] + done.stderr[-2000:]
    assert "FRAMES (1.0, 48.0)" in done.stdout
    return done.stdout


def test_the_zip_installs_and_generates_with_its_bundled_native_module(tmp_path):
    stdout = run_script(tmp_path, LEGACY_INSTALL, [build(tmp_path)], {"BLENDER_USER_SCRIPTS": str(tmp_path / "s")})
    installed = str(tmp_path / "s" / "addons" / "freetalker_blender" / "vendor")
    assert f"NATIVE {installed}/freetalker/__init__.py" in stdout
    assert f"ASSETS {installed}/assets" in stdout


@pytest.mark.skipif(not hasattr(bpy.context.preferences, "extensions"),
                    reason=f"Blender {VERSION} has no extensions (Blender 4.2+); the legacy zip is its package")
def test_the_extension_validates_installs_and_generates_with_its_wheel(tmp_path):
    user = tmp_path / "user"  # Blender 4.2+: config, scripts and extensions under one folder
    stdout = run_script(tmp_path, EXTENSION_INSTALL, [build(tmp_path, "--extension")],
                        {"BLENDER_USER_RESOURCES": str(user)})
    version = ".".join(map(str, freetalker_blender.bl_info["version"]))
    assert f"BUILT ['freetalker_blender-{version}.zip']" in stdout  # Blender's builder accepted the tree
    assert "ENABLED ['bl_ext.user_default.freetalker_blender']" in stdout
    site = user / "extensions" / ".local" / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}"
    assert f"NATIVE {site}/site-packages/freetalker/__init__.py" in stdout  # installed from the wheel
    assert f"ASSETS {user}/extensions/user_default/freetalker_blender/vendor/assets" in stdout


def test_a_symlinked_dev_install_uses_the_repository_build(tmp_path):
    addons = tmp_path / "s" / "addons"
    addons.mkdir(parents=True)
    (addons / "freetalker_blender").symlink_to(os.path.join(ROOT, "addon", "freetalker_blender"))
    stdout = run_script(tmp_path, SYMLINKED, env={"BLENDER_USER_SCRIPTS": str(tmp_path / "s")})
    build_dir = os.environ.get("FT_BUILD_DIR", os.path.join(ROOT, "build"))
    assert f"NATIVE {os.path.join(build_dir, 'python', 'freetalker', '__init__.py')}" in stdout
    assert "ASSETS None" in stdout
