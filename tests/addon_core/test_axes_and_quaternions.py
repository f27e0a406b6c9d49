import numpy as np
import pytest

from freetalker_blender.core import axes, quaternions as quat


def random_quats(rng, shape):
    return quat.normalize(rng.normal(size=shape + (4,)))


def test_up_forward_left_land_where_spec_says():
    up, face, left = axes.vectors_to_blender([[0, 1, 0], [0, 0, 1], [1, 0, 0]])
    assert np.allclose(up, [0, 0, 1])      # Y up → Z up
    assert np.allclose(face, [0, -1, 0])   # facing +Z → Blender's front (−Y)
    assert np.allclose(left, [1, 0, 0])    # subject's left stays +X
    assert np.allclose(axes.vectors_to_blender([[1, 2, 3]]), [[1, -3, 2]])  # (x, y, z) → (x, −z, y)


def test_vector_round_trip():
    v = np.random.default_rng(0).normal(size=(10, 3))
    assert np.allclose(axes.vectors_to_ft(axes.vectors_to_blender(v)), v)


def test_rotation_conversion_acts_the_same_on_converted_vectors():
    rng = np.random.default_rng(1)
    q, v = random_quats(rng, (20,)), rng.normal(size=(20, 3))
    rotated_then_converted = axes.vectors_to_blender(quat.rotate(q, v))
    converted_then_rotated = quat.rotate(axes.rotations_to_blender(q), axes.vectors_to_blender(v))
    assert np.allclose(rotated_then_converted, converted_then_rotated)
    assert np.allclose(np.abs(np.sum(axes.rotations_to_ft(axes.rotations_to_blender(q)) * q, axis=-1)), 1.0)


def test_hamilton_product_and_rotate():
    about_z = quat.from_axis_angle([0, 0, 1], np.pi / 2)
    assert np.allclose(quat.rotate(about_z, [1, 0, 0]), [0, 1, 0])
    assert np.allclose(quat.multiply(about_z, quat.conjugate(about_z)), [1, 0, 0, 0])


def test_make_continuous_removes_sign_flips_only():
    rng = np.random.default_rng(2)
    base = quat.slerp(np.tile([1.0, 0, 0, 0], (50, 1)), np.tile(random_quats(rng, ()), (50, 1)), np.linspace(0, 1, 50))
    flipped = base * np.where(rng.random(50) < 0.4, -1.0, 1.0)[:, None]
    fixed = quat.make_continuous(flipped[:, None, :], axis=0)[:, 0]
    assert np.all(np.sum(fixed[1:] * fixed[:-1], axis=-1) > 0)
    assert np.allclose(np.abs(np.sum(fixed * base, axis=-1)), 1.0)  # same rotations


@pytest.mark.parametrize("t", [0.0, 0.25, 1.0])
def test_slerp_keeps_constant_angular_speed(t):
    a = np.array([1.0, 0, 0, 0])
    b = quat.from_axis_angle([0, 1, 0], 1.2)
    assert np.allclose(quat.slerp(a, b, t), quat.from_axis_angle([0, 1, 0], 1.2 * t))
