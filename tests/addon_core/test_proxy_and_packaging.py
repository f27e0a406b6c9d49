import os

import numpy as np

from freetalker_blender.core import native_paths, proxy_body

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))


def test_proxy_body_is_closed_and_skinned():
    names = ["root", "pelvis", "left_hip", "left_index1"]
    heads = np.array([[0, 0, 0], [0, 0, 1.0], [0.1, 0, 0.9], [0.5, 0, 1.2]])
    tails = heads + [0, 0, 0.2]
    verts, faces, vertex_bone = proxy_body.build(names, heads, tails)
    assert len(verts) == len(vertex_bone) == 3 * (len(proxy_body.PROFILE) * proxy_body.SIDES + 2)
    assert "root" not in vertex_bone
    edges = {}
    for face in faces:
        for a, b in zip(face, face[1:] + face[:1]):
            edges[frozenset((a, b))] = edges.get(frozenset((a, b)), 0) + 1
    assert set(edges.values()) == {2}  # every edge shared by two faces: a closed surface
    assert proxy_body.bone_radius("left_index1") < proxy_body.bone_radius("left_hip") < proxy_body.bone_radius("pelvis")


def test_native_module_search_order(tmp_path, monkeypatch):
    for name in ("pref", "env"):
        (tmp_path / name / "freetalker").mkdir(parents=True)
        (tmp_path / name / "freetalker" / "__init__.py").write_text("")
    monkeypatch.setenv("FREETALKER_PYTHON", str(tmp_path / "env"))
    addon = os.path.join(ROOT, "addon", "freetalker_blender")
    assert native_paths.choose(str(tmp_path / "pref"), addon) == ("preferences", str(tmp_path / "pref"))
    assert native_paths.choose("", addon) == ("FREETALKER_PYTHON", str(tmp_path / "env"))
    monkeypatch.delenv("FREETALKER_PYTHON")
    origin, folder = native_paths.choose("", addon)
    assert origin in ("bundled", "repository build") and native_paths.has_package(folder)


def test_bl_info_and_manifest_agree():
    import ast
    import tomllib
    source = open(os.path.join(ROOT, "addon", "freetalker_blender", "__init__.py"), encoding="utf-8").read()
    bl_info = next(ast.literal_eval(n.value) for n in ast.parse(source).body
                   if isinstance(n, ast.Assign) and getattr(n.targets[0], "id", "") == "bl_info")
    with open(os.path.join(ROOT, "addon", "freetalker_blender", "blender_manifest.toml"), "rb") as f:
        manifest = tomllib.load(f)
    assert manifest["version"] == ".".join(map(str, bl_info["version"]))
    assert manifest["type"] == "add-on" and manifest["schema_version"] == "1.0.0"


def test_an_installed_copy_never_picks_the_repository_build(tmp_path, monkeypatch):
    """An extension or zip install is no repository: an absolute FT_BUILD_DIR must not leak into it."""
    monkeypatch.setenv("FT_BUILD_DIR", os.path.join(ROOT, "build"))
    installed = tmp_path / "extensions" / "user_default" / "freetalker_blender"
    installed.mkdir(parents=True)
    assert native_paths.repository_python_dir(str(installed)) == ""
    assert native_paths.repository_python_dir(os.path.join(ROOT, "addon", "freetalker_blender")) == \
        os.path.join(ROOT, "build", "python")
