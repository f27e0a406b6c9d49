import numpy as np
import pytest

import freetalker as ft
from freetalker import feature_layout as L


@pytest.fixture(scope="module")
def beat2_clip(shared):
    return ft.resample(ft.read_smplx_npz(str(shared / "data/beat2/2_scott_0_1_1.npz")).clip, 20.0)


def test_encode_layout_and_round_trip(beat2_clip, skeleton):
    feats, canon = ft.encode(beat2_clip)
    assert feats.shape == (beat2_clip.frames - 1, 659)
    assert L.DIM == 659 and L.CONTACTS == 655
    # Frame 0 pelvis at the origin in x/z, floor at 0.
    pelvis0 = canon.apply(ft.fk(beat2_clip)[0, 0])
    assert abs(pelvis0[0]) < 1e-12 and abs(pelvis0[2]) < 1e-12
    assert feats[0, L.ROOT_HEIGHT] > 0.8  # a standing speaker's pelvis
    contacts = feats[:, L.CONTACTS:]
    assert set(np.unique(contacts)) <= {0.0, 1.0}
    assert contacts.mean() > 0.5  # a speaker mostly stands still

    back = ft.decode(feats.astype(np.float32))
    expected = ft.canonicalize(skeleton, beat2_clip, canon)
    p_expected = ft.fk(expected)[: feats.shape[0]]
    p_back = ft.fk(back.clip)
    assert np.abs(p_back - p_expected).max() < 1e-3
    assert np.abs(back.positions - p_expected).max() < 1e-3
    dots = np.abs(np.sum(back.clip.rotations * expected.rotations[: feats.shape[0]], axis=-1))
    assert np.degrees(2 * np.arccos(np.clip(dots, 0, 1))).max() < 0.5


def test_humanml3d_vectors_reproduced(shared):
    joints = np.load(shared / "data/humanml3d/new_joints/012314.npy")
    vecs = np.load(shared / "data/humanml3d/new_joint_vecs/012314.npy")
    ours = ft.encode_humanml3d(joints)
    assert ours.shape == (joints.shape[0] - 1, 263)
    # Rows the heading smoothing (radius 80) cannot carry the missing final frame into.
    np.testing.assert_allclose(ours[:-80], vecs[: ours.shape[0] - 80], atol=1e-4)
    np.testing.assert_allclose(ft.recover_from_ric(vecs, 22), joints, atol=1e-5)


def test_decode_rejects_wrong_width():
    with pytest.raises(ValueError, match="659"):
        ft.decode(np.zeros((10, 263)))
    with pytest.raises(ValueError, match="NaN"):
        bad = np.zeros((4, 659))
        bad[2, 100] = np.nan
        ft.decode(bad)


def test_z_up_input_is_detected_and_converted(beat2_clip, skeleton):
    # Rotate the (Y-up) BEAT2 clip into an AMASS-like Z-up world and back.
    z_up = ft.transform_world(skeleton, beat2_clip, np.array([np.cos(np.pi / 4), np.sin(np.pi / 4), 0, 0]), np.zeros(3))
    assert ft.detect_up_axis(skeleton, z_up) == "Z"
    assert ft.detect_up_axis(skeleton, beat2_clip) == "Y"
    y_up = ft.to_y_up(skeleton, z_up, "Z")
    np.testing.assert_allclose(ft.fk(y_up), ft.fk(beat2_clip), atol=1e-9)
