"""Entry point for headless batch runs, in either kind of Blender:

    blender -b [scene.blend] -P <add-on folder>/cli.py -- TIMELINE.json [options]
    python <add-on folder>/cli.py -- TIMELINE.json [--open scene.blend] [options]   # Blender as a module (bpy)

Blender runs this file as a plain script; a Python with the `bpy` module (PyPI's wheel) runs it the
same way, Blender starting when bpy is imported. Either way it puts the add-on's parent folder on
sys.path, imports and registers the add-on (unless it is already enabled) and hands the arguments
after `--` (under the module: all of them, when there is no `--`) to
freetalker_blender.blender.cli.main. `--help` after `--` lists the options.
"""
import os
import sys


def _arguments():
    if "--" in sys.argv:
        return sys.argv[sys.argv.index("--") + 1:]
    import bpy
    # Inside the Blender executable everything before "--" is Blender's own; a bpy module has no such arguments.
    return [] if bpy.app.binary_path else sys.argv[1:]


if __name__ == "__main__":
    here = os.path.dirname(os.path.abspath(__file__))
    sys.path.insert(0, os.path.dirname(here))
    try:
        import bpy  # noqa: F401  (inside Blender it is already there)
    except ImportError:
        sys.exit(f"freetalker: error: {sys.executable} has no bpy module: run this file with "
                 "`blender -b -P cli.py -- …` or with a Python that has Blender's bpy module installed")
    package = __import__(os.path.basename(here))
    package.register()
    from importlib import import_module

    cli = import_module(package.__name__ + ".blender.cli")
    code = cli.main(_arguments())
    if code:
        sys.exit(code)  # a SystemExit from a -P script ends Blender with that status; 0 lets it quit normally
