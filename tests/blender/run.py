"""pytest inside Blender (MolecularNodes' shim, anchors.md A2): the arguments after `--` go to pytest.

    blender -b --factory-startup --python-exit-code 1 -P tests/blender/run.py -- tests/blender/addon -q

Debian's Blender runs the system Python 3.11, so python3-pytest and numpy import as they are.
Exit status: pytest's, except that "no tests collected" (5) counts as a failure.
"""
import os
import sys

import pytest

argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
os.environ.setdefault("PYTHONDONTWRITEBYTECODE", "1")
code = int(pytest.main(argv + ["-p", "no:cacheprovider"]))
sys.exit(1 if code == 5 else code)
