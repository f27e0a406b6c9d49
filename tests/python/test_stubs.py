"""The typed stubs (python/freetalker/_native.pyi, _engine.pyi) name exactly what the modules export, so an
editor's completion and type checks match the real API (regenerate with tools/make_stubs.sh)."""
import ast
import importlib
import pathlib

import pytest

STUBS = pathlib.Path(__file__).resolve().parents[2] / "python" / "freetalker"


def stub_names(module):
    tree = ast.parse((STUBS / f"{module}.pyi").read_text())
    names = set()
    for node in tree.body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            names.add(node.name)
        elif isinstance(node, ast.AnnAssign) and isinstance(node.target, ast.Name):
            names.add(node.target.id)
        elif isinstance(node, ast.Assign):
            names.update(t.id for t in node.targets if isinstance(t, ast.Name))
    return {n for n in names if not n.startswith("_")}


@pytest.mark.parametrize("module", ["_native", "_engine"])
def test_stub_lists_every_public_name_of_the_module(module):
    real = importlib.import_module(f"freetalker.{module}")
    exported = {n for n in dir(real) if not n.startswith("_")}
    stubbed = stub_names(module)
    assert exported - stubbed == set(), f"{module}.pyi lacks {sorted(exported - stubbed)}: run tools/make_stubs.sh"
    assert stubbed - exported == set(), f"{module}.pyi names what the module lacks: {sorted(stubbed - exported)}"
