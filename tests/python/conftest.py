"""Shared fixtures: paths to the real data in ../shared and the built freetalker package."""
import os
import pathlib

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[2]
SHARED = pathlib.Path(os.environ.get("FT_SHARED_DIR", ROOT.parent / "shared"))


@pytest.fixture(scope="session")
def shared():
    if not SHARED.is_dir():
        pytest.fail(f"shared data folder not found at {SHARED} (set FT_SHARED_DIR)")
    return SHARED


@pytest.fixture(scope="session")
def skeleton():
    import freetalker as ft

    return ft.smplx_skeleton()
