"""The pose maths against Blender's own composition rule, simulated with numpy.

Blender poses bone j (rest rotation R_j in armature space, pose quaternion B_j) as
world_j = world_parent · R_parent⁻¹ · R_j · B_j, and its head at world_parent·(R_parent⁻¹·(h_j − h_parent)) + …
The add-on must make that equal FreeTalker's FK converted to Z up, for any bone orientations.
"""
import numpy as np

from freetalker_blender.core import axes, quaternions as quat, rig_pose

PARENTS = [-1, 0, 0, 0, 1, 2, 3, 6]  # a small tree with the SMPL-X shape near the pelvis


def ft_forward_kinematics(local, rest_positions, translation):
    """FreeTalker FK (kinematics.h): p_j = p_parent + G_parent · offset_j, p_0 = rest_0 + trans."""
    T, J = local.shape[:2]
    world = np.zeros_like(local)
    pos = np.zeros((T, J, 3))
    for j, p in enumerate(PARENTS):
        if p < 0:
            world[:, j], pos[:, j] = local[:, j], rest_positions[j] + translation
        else:
            world[:, j] = quat.multiply(world[:, p], local[:, j])
            pos[:, j] = pos[:, p] + quat.rotate(world[:, p], rest_positions[j] - rest_positions[p])
    return world, pos


def blender_pose(pose, rest_rot, heads, location):
    """Blender's armature evaluation: bone world rotations and head positions (root bone at rest, identity)."""
    T, J = pose.shape[:2]
    world = np.zeros_like(pose)
    pos = np.zeros((T, J, 3))
    for j, p in enumerate(PARENTS):
        if p < 0:  # parent is the unposed root bone: rest-relative = R_j
            world[:, j] = quat.multiply(rest_rot[j], pose[:, j])
            pos[:, j] = heads[j] + quat.rotate(rest_rot[j], location)
        else:
            relative = quat.multiply(quat.conjugate(rest_rot[p]), rest_rot[j])
            world[:, j] = quat.multiply(quat.multiply(world[:, p], relative), pose[:, j])
            offset = quat.rotate(quat.conjugate(rest_rot[p]), heads[j] - heads[p])
            pos[:, j] = pos[:, p] + quat.rotate(world[:, p], offset)
    return world, pos


def test_posed_rig_matches_freetalker_fk_in_blender_axes():
    rng = np.random.default_rng(3)
    T, J = 6, len(PARENTS)
    local = quat.normalize(rng.normal(size=(T, J, 4)))
    rest_positions = rng.normal(size=(J, 3)) * 0.3
    translation = rng.normal(size=(T, 3))
    rest_rot = quat.normalize(rng.normal(size=(J, 4)))  # arbitrary bone rolls and directions
    heads = axes.vectors_to_blender(rest_positions)

    pose = rig_pose.pose_rotations(local, rest_rot)
    location = rig_pose.pelvis_locations(translation, rest_rot[0])
    b_world, b_pos = blender_pose(pose, rest_rot, heads, location)
    f_world, f_pos = ft_forward_kinematics(local, rest_positions, translation)

    assert np.allclose(b_pos, axes.vectors_to_blender(f_pos), atol=1e-9)
    expected = quat.multiply(axes.rotations_to_blender(f_world), rest_rot[None])
    assert np.allclose(np.abs(np.sum(b_world * expected, axis=-1)), 1.0, atol=1e-9)


def test_round_trip_and_continuity():
    rng = np.random.default_rng(4)
    local = quat.normalize(rng.normal(size=(30, 5, 4)))
    rest = quat.normalize(rng.normal(size=(5, 4)))
    pose = rig_pose.pose_rotations(local, rest)
    assert np.all(np.sum(pose[1:] * pose[:-1], axis=-1) >= 0)
    back = rig_pose.local_rotations(pose, rest)
    assert np.allclose(np.abs(np.sum(back * local, axis=-1)), 1.0)
    t = rng.normal(size=(30, 3))
    assert np.allclose(rig_pose.translation_from_locations(rig_pose.pelvis_locations(t, rest[0], 100.0), rest[0],
                                                           100.0), t)


def test_identity_rest_bones_only_change_axes():
    q = quat.from_axis_angle([0, 1, 0], 0.5)[None, None]  # turn about FreeTalker's up
    pose = rig_pose.pose_rotations(q, [[1, 0, 0, 0]])
    assert np.allclose(pose[0, 0], quat.from_axis_angle([0, 0, 1], 0.5))  # = a turn about Blender's up
