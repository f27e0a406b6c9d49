"""Runs inside Blender: `import freetalker` works there and gives the same numbers as outside.

    blender -b --factory-startup --python-exit-code 1 -P tests/blender/test_module_in_blender.py -- BUILD_DIR SHARED_DIR
    <bpy venv>/bin/python tests/blender/test_module_in_blender.py -- BUILD_DIR SHARED_DIR     # Blender as a module
"""
import sys

argv = sys.argv[sys.argv.index("--") + 1:]
build_dir, shared_dir = argv[0], argv[1]
sys.path.insert(0, f"{build_dir}/python")

import bpy  # noqa: E402  (proves we are inside Blender)
import numpy as np  # noqa: E402

import freetalker as ft  # noqa: E402

clip = ft.resample(ft.read_smplx_npz(f"{shared_dir}/data/beat2/2_scott_0_1_1.npz").clip, 20.0)
feats, canon = ft.encode(clip)
assert feats.shape == (clip.frames - 1, 659), feats.shape
back = ft.decode(feats)
expected = ft.fk(ft.canonicalize(ft.smplx_skeleton(), clip, canon))[: feats.shape[0]]
err = float(np.abs(ft.fk(back.clip) - expected).max())
assert err < 1e-6, err
try:
    ft.read_bvh(f"{build_dir}/does-not-exist.bvh")
    raise AssertionError("expected FileNotFoundError")
except FileNotFoundError as e:
    assert "does-not-exist.bvh" in str(e), e
print(f"freetalker {ft.__version__} inside Blender {bpy.app.version_string}: 659-d round trip error {err:.2e} m")
