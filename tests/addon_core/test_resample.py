import numpy as np

from freetalker_blender.core import quaternions as quat, resample


def test_same_rate_is_a_copy_and_length_follows_duration():
    rot = quat.normalize(np.random.default_rng(0).normal(size=(40, 3, 4)))
    trans = np.zeros((40, 3))
    r, t = resample.resample(rot, trans, 30.0, 30.0)
    assert np.array_equal(r, rot) and r is not rot
    r, t = resample.resample(rot, trans, 20.0, 30.0)
    assert r.shape == (60, 3, 4) and t.shape == (60, 3)
    assert resample.resampled_length(100, 20.0, 29.97) == 150


def test_resample_matches_the_native_slerp(ft):
    rng = np.random.default_rng(1)
    rot = quat.make_continuous(quat.normalize(np.cumsum(rng.normal(size=(25, 55, 4)) * 0.1, axis=0) + [4, 0, 0, 0]))
    trans = np.cumsum(rng.normal(size=(25, 3)) * 0.01, axis=0)
    native = ft.resample(ft.MotionClip(rot, trans, 20.0), 30.0)
    r, t = resample.resample(rot, trans, 20.0, 30.0)
    # Frames as intervals: 25 frames are 1.25 s, so 38 frames at 30 fps; the native resampler spans the
    # samples ((25 − 1) / 20 s → 37 frames). Where both have a frame it sits at the same time k / 30 s.
    assert r.shape[0] == 38 and native.frames == 37
    n = native.frames
    assert np.allclose(np.abs(np.sum(r[:n] * native.rotations, axis=-1)), 1.0, atol=1e-6)
    assert np.allclose(t[:n], native.translation, atol=1e-9)

