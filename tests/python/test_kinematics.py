import numpy as np
import pytest

import freetalker as ft


def test_skeleton_is_smplx_y_up(skeleton):
    assert skeleton.num_joints == 55
    assert skeleton.names[:3] == ["pelvis", "left_hip", "right_hip"]
    assert skeleton.parents[0] == -1 and skeleton.parents[15] == 12
    rest = np.asarray(skeleton.rest)
    assert rest.shape == (55, 3)
    assert rest[15, 1] - rest[0, 1] > 0.4  # head above pelvis along +Y
    assert rest[16, 0] > 0 > rest[17, 0]  # left shoulder at +X


def test_rotation_conversions_round_trip():
    rng = np.random.default_rng(0)
    aa = rng.normal(size=(10, 55, 3))
    aa *= (rng.uniform(0, 3.1, size=(10, 55, 1)) / np.linalg.norm(aa, axis=-1, keepdims=True))  # angles < π
    q = ft.quat_from_axis_angle(aa)
    assert q.shape == (10, 55, 4)
    np.testing.assert_allclose(np.linalg.norm(q, axis=-1), 1.0, atol=1e-12)
    np.testing.assert_allclose(ft.axis_angle_from_quat(q), aa, atol=1e-10)
    six = ft.rot6d_from_quat(q)
    assert six.shape == (10, 55, 6)
    m = ft.matrix_from_quat(q)
    np.testing.assert_allclose(six[..., 0:3], m[..., :, 0], atol=1e-12)  # first column
    np.testing.assert_allclose(six[..., 3:6], m[..., :, 1], atol=1e-12)  # second column
    back = ft.quat_from_rot6d(six)
    np.testing.assert_allclose(np.abs(np.sum(back * q, axis=-1)), 1.0, atol=1e-10)


def test_fk_matches_a_numpy_reference(skeleton):
    rng = np.random.default_rng(1)
    frames = 4
    aa = rng.normal(size=(frames, 55, 3)) * 0.5
    trans = rng.normal(size=(frames, 3))
    clip = ft.MotionClip(ft.quat_from_axis_angle(aa), trans, 30.0)
    pos = ft.fk(clip)
    mats = ft.matrix_from_quat(clip.rotations)
    rest = np.asarray(skeleton.rest)
    for t in range(frames):
        world = [None] * 55
        expected = np.zeros((55, 3))
        for j, p in enumerate(skeleton.parents):
            if p < 0:
                world[j] = mats[t, j]
                expected[j] = rest[j] + trans[t]
            else:
                world[j] = world[p] @ mats[t, j]
                expected[j] = expected[p] + world[p] @ (rest[j] - rest[p])
        np.testing.assert_allclose(pos[t], expected, atol=1e-12)


def test_resample_30_to_20(shared):
    clip = ft.read_smplx_npz(str(shared / "data/beat2/2_scott_0_1_1.npz")).clip
    out = ft.resample(clip, 20.0)
    assert out.fps == 20.0
    assert out.frames == (clip.frames - 1) * 2 // 3 + 1
    # Every third 30 fps frame lands exactly on a 20 fps frame.
    np.testing.assert_allclose(out.translation[2], clip.translation[3], atol=1e-12)


def test_bad_shapes_raise_value_error():
    with pytest.raises(ValueError, match="rotations"):
        ft.MotionClip(np.zeros((3, 55, 3)), np.zeros((3, 3)), 20.0)
    with pytest.raises(ValueError, match=r"\(\.\.\., 3\)"):
        ft.quat_from_axis_angle(np.zeros((4, 2)))
    with pytest.raises(ValueError, match="fps"):
        ft.MotionClip(ft.quat_from_axis_angle(np.zeros((3, 55, 3))), np.zeros((3, 3)), -1.0)
    with pytest.raises(ValueError):
        ft.resample(ft.MotionClip(5, 55, 30.0), 0.0)
