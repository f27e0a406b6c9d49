"""pytest inside Blender (MolecularNodes' shim, anchors.md A2): the arguments after `--` go to pytest.

    blender -b --factory-startup --python-exit-code 1 -P tests/blender/run.py -- tests/blender/addon -q
    <venv>/bin/python tests/blender/run.py -- tests/blender/addon -q     # Blender as a Python module (bpy)

Debian's Blender runs the system Python 3.11, and the bpy venvs of ./setup.sh see Debian's packages,
so python3-pytest and numpy import as they are. With FT_BLENDER_SUMMARY=FILE the outcome is also
written there as JSON (Blender version, passed/failed/skipped, each skip reason) for
run_blender_tests.sh's per-version lines. Exit status: pytest's, except that "no tests collected" (5)
counts as a failure.
"""
import json
import os
import sys

import bpy
import pytest


class Summary:
    """Counts outcomes the way pytest's own summary line does, and keeps the reasons for skips."""

    def __init__(self):
        self.counts = {"passed": 0, "failed": 0, "skipped": 0}
        self.skips = []

    def pytest_runtest_logreport(self, report):
        if report.failed:  # a failing setup or teardown counts as a failure too
            self.counts["failed"] += 1
        elif report.skipped:
            self.counts["skipped"] += 1
            reason = report.longrepr[2] if isinstance(report.longrepr, tuple) else str(report.longrepr)
            self.skips.append(f"{report.nodeid.split('/')[-1]}: {reason.removeprefix('Skipped: ')}")
        elif report.when == "call":
            self.counts["passed"] += 1

    def pytest_collectreport(self, report):
        if report.failed:
            self.counts["failed"] += 1


argv = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
os.environ.setdefault("PYTHONDONTWRITEBYTECODE", "1")
summary = Summary()
code = int(pytest.main(argv + ["-p", "no:cacheprovider"], plugins=[summary]))
if os.environ.get("FT_BLENDER_SUMMARY"):
    with open(os.environ["FT_BLENDER_SUMMARY"], "w", encoding="utf-8") as f:
        json.dump({"blender": bpy.app.version_string, "module": not bpy.app.binary_path, **summary.counts,
                   "skips": summary.skips}, f)
sys.exit(1 if code == 5 else code)
