"""Plain pytest on the add-on's bpy-free core: `/usr/bin/python3 -m pytest tests/addon_core`.

The add-on package imports without bpy (only core/ is usable then). Tests that also need the native
module find it in FT_BUILD_DIR/python (default build/python) and skip when it is not built.
"""
import os
import sys

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
sys.path.insert(0, os.path.join(ROOT, "addon"))
_build = os.environ.get("FT_BUILD_DIR", os.path.join(ROOT, "build"))
sys.path.insert(0, os.path.join(_build, "python"))

TINY_MODEL = os.path.join(ROOT, "assets", "models", "tiny-random.ftm")


@pytest.fixture(scope="session")
def ft():
    return pytest.importorskip("freetalker", reason="native module not built (run ./setup.sh)")
