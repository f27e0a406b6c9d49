import subprocess

import numpy as np
import pytest

import freetalker as ft


def test_npy_round_trip_keeps_dtype(tmp_path):
    for dtype in (np.float32, np.float64, np.int32, np.int64, np.uint8, np.bool_):
        a = (np.arange(24).reshape(2, 3, 4) % 5).astype(dtype)
        path = tmp_path / f"a_{np.dtype(dtype).name}.npy"
        ft.write_npy(str(path), a)
        np.testing.assert_array_equal(np.load(path), a)  # numpy reads ours
        back = ft.read_npy(str(path))
        assert back.dtype == a.dtype
        np.testing.assert_array_equal(back, a)


def test_npz_reads_real_beat2(shared):
    z = ft.read_npz(str(shared / "data/beat2/2_scott_0_1_1.npz"))
    ref = np.load(shared / "data/beat2/2_scott_0_1_1.npz")
    assert set(z) == set(ref.files)
    np.testing.assert_array_equal(z["poses"], ref["poses"])
    assert z["gender"] == "neutral"
    assert int(z["mocap_frame_rate"]) == 30


def test_smplx_npz_round_trip(tmp_path, shared):
    m = ft.read_smplx_npz(str(shared / "data/beat2/2_scott_0_1_1.npz"))
    assert m.clip.frames == 1906 and m.clip.fps == 30 and m.gender == "neutral"
    out = tmp_path / "out.npz"
    ft.write_smplx_npz(str(out), m)
    ref = np.load(out)
    np.testing.assert_allclose(ft.quat_from_axis_angle(ref["poses"].reshape(-1, 55, 3)), m.clip.rotations, atol=1e-7)
    back = ft.read_smplx_npz(str(out))
    np.testing.assert_allclose(back.clip.translation, m.clip.translation)


def test_bvh_round_trip(tmp_path, skeleton, shared):
    clip = ft.resample(ft.read_smplx_npz(str(shared / "data/beat2/2_scott_0_1_1.npz")).clip, 20.0)
    for order in ("ZXY", "XYZ"):
        path = tmp_path / f"talk_{order}.bvh"
        ft.write_smplx_bvh(str(path), skeleton, clip, order)
        bvh = ft.read_bvh(str(path))
        # BVH lists joints depth-first; the SMPL-X order differs, the names are the same set.
        assert sorted(bvh.names) == sorted(skeleton.names) and bvh.num_frames == clip.frames
        back = ft.smplx_clip_from_bvh(bvh, skeleton)
        dots = np.abs(np.sum(back.rotations * clip.rotations, axis=-1))
        assert (2 * np.arccos(np.clip(dots, 0, 1))).max() < 1e-4
        order_in_file = [bvh.index_of(name) for name in skeleton.names]
        np.testing.assert_allclose(ft.bvh_world_positions(bvh)[:, order_in_file], ft.fk(clip), atol=1e-5)


def test_cmu_bvh_parses(shared):
    bvh = ft.read_bvh(str(shared / "data/cmu/01_01.bvh"))
    assert len(bvh.joints) == 31 and bvh.joints[0].name == "Hips"
    assert abs(bvh.frame_time - 1 / 120) < 1e-6
    assert ft.bvh_world_positions(bvh).shape == (bvh.num_frames, 31, 3)


@pytest.mark.parametrize(
    "content, match",
    [(b"", "empty|magic|short|truncat"), (b"\x93NUMPY\x01\x00\x10\x00{'descr': '<f8'", "header|truncat"),
     (b"PK\x03\x04garbage", "zip|npz|magic")],
)
def test_hostile_files_raise_value_error(tmp_path, content, match):
    path = tmp_path / "bad.npy"
    path.write_bytes(content)
    with pytest.raises(ValueError, match="bad.npy"):
        ft.read_npy(str(path))
    path = tmp_path / "bad.npz"
    path.write_bytes(content)
    with pytest.raises(ValueError, match="bad.npz"):
        ft.read_npz(str(path))
    with pytest.raises(ValueError, match="bad.npz"):
        ft.read_smplx_npz(str(path))
    path = tmp_path / "bad.bvh"
    path.write_bytes(content)
    with pytest.raises(ValueError, match="bad.bvh"):
        ft.read_bvh(str(path))


def test_missing_file_names_it(tmp_path):
    with pytest.raises(FileNotFoundError, match="nope.npz"):
        ft.read_smplx_npz(str(tmp_path / "nope.npz"))


def test_load_motion_reads_npz_and_bvh_into_y_up(tmp_path, skeleton, shared):
    beat2 = shared / "data/beat2/2_scott_0_1_1.npz"
    clip = ft.load_motion(beat2)                       # a pathlib.Path, up axis detected
    assert clip.frames == 1906 and clip.fps == 30
    np.testing.assert_allclose(ft.load_motion(str(beat2), up="y").rotations, clip.rotations)   # BEAT2 is Y up
    path = tmp_path / "talk.bvh"
    ft.write_smplx_bvh(str(path), skeleton, ft.resample(clip, ft.MODEL_FPS))
    from_bvh = ft.load_motion(path)
    assert from_bvh.frames == ft.resample(clip, ft.MODEL_FPS).frames and from_bvh.fps == ft.MODEL_FPS
    # Forced Z up turns the body over: the head is then no longer above the pelvis along +Y.
    head, pelvis = skeleton.names.index("head"), 0
    upright, turned = ft.fk(clip)[0], ft.fk(ft.load_motion(beat2, up="z"))[0]
    assert upright[head, 1] > upright[pelvis, 1] + 0.4 and turned[head, 1] < turned[pelvis, 1] + 0.2


@pytest.mark.parametrize("name, up, match", [("2_scott_0_1_1.TextGrid", "auto", "unsupported motion file"),
                                             ("2_scott_0_1_1.npz", "x", "up axis must be auto, y or z")])
def test_load_motion_names_the_problem(shared, name, up, match):
    path = shared / "data/beat2" / name
    with pytest.raises(ValueError, match=match):
        ft.load_motion(path, up=up)
