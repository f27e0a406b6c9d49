import numpy as np

from freetalker_blender.core import bone_map, keyframe_arrays

JOINTS = ["pelvis", "left_hip", "left_eye_smplhf", "right_eye_smplhf", "jaw"]


def test_channel_layout_one_key_per_frame_per_channel():
    T = 7
    frames = keyframe_arrays.key_frames(10, T)
    rotations = np.random.default_rng(0).normal(size=(T, 3, 4))
    locations = np.arange(T * 3, dtype=float).reshape(T, 3)
    channels = keyframe_arrays.pose_channels(frames, ["pelvis", None, 'od"d'], rotations, "pelvis", locations)
    assert len(channels) == 3 + 2 * 4  # pelvis location + 4 quaternion curves for each mapped bone
    loc_y = channels[1]
    assert loc_y.data_path == 'pose.bones["pelvis"].location' and loc_y.index == 1 and loc_y.group == "pelvis"
    assert loc_y.co.dtype == np.float32 and len(loc_y.co) == 2 * T
    assert np.array_equal(loc_y.co[0::2], np.arange(10, 17)) and np.array_equal(loc_y.co[1::2], locations[:, 1])
    last = channels[-1]
    assert last.data_path == 'pose.bones["od\\"d"].rotation_quaternion' and last.index == 3
    assert np.allclose(last.co[1::2], rotations[:, 2, 3])


def test_bone_map_accepts_both_eye_names_and_case():
    mpi = bone_map.map_joints_to_bones(JOINTS, ["root", "pelvis", "left_hip", "left_eye_smplhf", "right_eye_smplhf",
                                                "jaw"])
    meshcapade = bone_map.map_joints_to_bones(JOINTS, ["Pelvis", "left_hip", "left_eye", "right_eye"])
    assert mpi == JOINTS
    assert meshcapade == ["Pelvis", "left_hip", "left_eye", "right_eye", None]
    assert bone_map.missing_joints(JOINTS, meshcapade) == ["jaw"]


def test_is_smplx_rig_needs_the_pelvis_and_most_joints():
    assert bone_map.is_smplx_rig(JOINTS, JOINTS)
    assert not bone_map.is_smplx_rig(JOINTS, JOINTS[1:])
    assert not bone_map.is_smplx_rig(JOINTS, ["pelvis", "Bone"])


def test_tail_child_prefers_the_spine_and_middle_finger():
    assert bone_map.tail_child("pelvis", ["left_hip", "right_hip", "spine1"]) == "spine1"
    assert bone_map.tail_child("left_wrist", ["left_index1", "left_middle1"]) == "left_middle1"
    assert bone_map.tail_child("left_knee", ["left_ankle"]) == "left_ankle"
    assert bone_map.tail_child("left_index3", []) is None
