"""Entry point for `blender -b [scene.blend] -P <add-on folder>/cli.py -- TIMELINE.json [options]`.

Blender runs this file as a plain script, so it puts the add-on's parent folder on sys.path, imports
and registers the add-on (unless it is already enabled) and hands the arguments after `--` to
freetalker_blender.blender.cli.main. `--help` after `--` lists the options.
"""
import os
import sys

if __name__ == "__main__":
    here = os.path.dirname(os.path.abspath(__file__))
    sys.path.insert(0, os.path.dirname(here))
    package = __import__(os.path.basename(here))
    package.register()
    from importlib import import_module

    cli = import_module(package.__name__ + ".blender.cli")
    code = cli.main(cli.argv_after_double_dash())
    if code:
        sys.exit(code)  # a SystemExit from a -P script ends Blender with that status; 0 lets it quit normally
