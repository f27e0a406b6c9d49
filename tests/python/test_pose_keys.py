"""Keys as constraints (issue 19 §3, engine/pose_keys.h): a keyed pose is hit at its frame — the rig's
hands (forward kinematics of the rotations and translation) within 3 cm — with no pop before or after,
and a key of a few joints fixes just those."""
import numpy as np
import pytest

import freetalker as ft

STEPS = dict(steps=20, method="ddim", threads=2)
KEY_FRAME = 60  # 2.0 s at 30 fps: model row 40
HANDS = (20, 21)  # SMPL-X wrists
RIGHT_ARM = ("right_collar", "right_shoulder", "right_elbow", "right_wrist")


def talk(text="a person waves with the right hand", keys=None, seed=3):
    timeline = {"fps": 30, "seed": seed, "segments": [{"start": 0.0, "end": 4.0, "text": text}]}
    if keys is not None:
        timeline["keys"] = keys
    return timeline


def pose_key(motion, frame, joints=None, root=True):
    names = list(ft.smplx_skeleton().names)
    key = {"frame": KEY_FRAME, "rotations": {n: [float(v) for v in motion["rotations"][frame, names.index(n)]]
                                             for n in (joints or names)}}
    if root:
        key["translation"] = [float(v) for v in motion["translation"][frame]]
    return key


def fk(motion):
    return ft.fk(ft.MotionClip(motion["rotations"], motion["translation"], float(motion["fps"])))


def angles(a, b):
    """Per-joint angle (rad) between two (J, 4) rotation sets."""
    return 2 * np.arccos(np.clip(np.abs(np.sum(a * b, axis=-1)), 0, 1))


def speeds(motion):
    """(T − 1,) the fastest joint rotation per frame step, rad per frame."""
    r = motion["rotations"]
    return np.array([angles(r[t], r[t + 1]).max() for t in range(len(r) - 1)])


@pytest.fixture(scope="module")
def donor():
    """A pose the waving take does not reach by itself: its own frame 60 with both arms raised to the
    side and the right elbow bent (the shipped model at γ 1 moves little)."""
    free = ft.generate(talk(), **STEPS)
    names = list(ft.smplx_skeleton().names)
    posed = {k: v.copy() for k, v in free.items() if isinstance(v, np.ndarray)}
    posed["fps"] = free["fps"]
    raised = {"right_shoulder": [0.0, 0.0, 1.2], "left_shoulder": [0.0, 0.0, -1.2], "right_elbow": [0.0, -1.3, 0.0]}
    for name, axis_angle in raised.items():
        posed["rotations"][KEY_FRAME, names.index(name)] = ft.quat_from_axis_angle(np.array(axis_angle))
    return posed


def test_a_keyed_pose_is_hit_at_its_frame(donor):
    free = ft.generate(talk(), **STEPS)
    keyed = ft.generate(talk(keys=[pose_key(donor, KEY_FRAME)]), **STEPS)
    target = fk(donor)[KEY_FRAME].reshape(-1, 3)
    hands = np.linalg.norm(fk(keyed)[KEY_FRAME].reshape(-1, 3)[list(HANDS)] - target[list(HANDS)], axis=1)
    far = np.linalg.norm(fk(free)[KEY_FRAME].reshape(-1, 3)[list(HANDS)] - target[list(HANDS)], axis=1)
    print(f"hands from the key: keyed {hands.round(4)} m, unconstrained {far.round(3)} m")
    assert hands.max() < 0.03 and far.max() > 0.1  # the key moved them, by more than the tolerance
    assert angles(keyed["rotations"][KEY_FRAME], donor["rotations"][KEY_FRAME]).max() < 0.01
    ric = np.linalg.norm(keyed["joints"][KEY_FRAME][list(HANDS)] - target[list(HANDS)], axis=1)
    assert ric.max() < 0.03  # the output's joint positions agree with the rig's pose there
    (info,) = keyed["report"]["keys"]
    assert info["model_frames"] == [40, 41] and info["root_waypoint"]
    assert np.linalg.norm(np.array(keyed["report"]["arrivals"][0]["reached"]) - target[0, [0, 2]]) < 1e-3


def test_the_motion_eases_into_and_out_of_the_key_without_a_pop(donor):
    names = list(ft.smplx_skeleton().names)
    elbow = names.index("right_elbow")
    free = ft.generate(talk(), **STEPS)
    distance = angles(free["rotations"][KEY_FRAME, [elbow]], donor["rotations"][KEY_FRAME, [elbow]])[0]
    for ease in (0.25, 0.5, 1.0):
        key = dict(pose_key(donor, KEY_FRAME), ease=ease)
        r = ft.generate(talk(keys=[key]), **STEPS)["rotations"][:, elbow]
        speed = np.array([angles(r[t:t + 1], r[t + 1:t + 2])[0] for t in range(len(r) - 1)])
        # A plain raised-cosine ease over N = ease · 30 frames peaks at speed distance · π / (2N) and at a
        # change of speed of distance · π² / (2N²) per frame.
        frames = ease * 30
        smooth_peak, smooth_change = distance * np.pi / (2 * frames), distance * np.pi ** 2 / (2 * frames ** 2)
        # Within the ease window on either side of the key (the take moves on its own elsewhere).
        window = np.abs(np.arange(len(speed)) + 0.5 - KEY_FRAME) <= frames
        peak = speed[window].max()
        change = np.abs(np.diff(speed))[window[1:] & window[:-1]].max()
        print(f"ease {ease} s: elbow peak {peak:.3f} rad/frame for a {distance:.2f}-rad key (cosine ease "
              f"{smooth_peak:.3f}); largest change of speed {change:.3f} (cosine ease {smooth_change:.3f})")
        assert peak <= 1.5 * smooth_peak + 0.05  # eased, not snapped
        assert change <= 2 * smooth_change + 0.1  # no step in speed: no pop (blending 6D linearly stepped by 0.6)


def test_a_key_of_one_arm_fixes_just_that_arm(donor):
    free = ft.generate(talk(), **STEPS)
    keyed = ft.generate(talk(keys=[pose_key(donor, KEY_FRAME, joints=RIGHT_ARM, root=False)]), **STEPS)
    names = list(ft.smplx_skeleton().names)
    arm = [names.index(n) for n in RIGHT_ARM]
    assert angles(keyed["rotations"][KEY_FRAME, arm], donor["rotations"][KEY_FRAME, arm]).max() < 0.01
    assert angles(free["rotations"][KEY_FRAME, arm], donor["rotations"][KEY_FRAME, arm]).max() > 0.1
    assert "arrivals" not in keyed["report"]  # no root keyed: the path is the model's


def test_bad_keys_are_refused_naming_the_key():
    cases = [({"frame": 60}, "key 1: keys nothing"),
             ({"time": 9.0, "translation": [0, 0, 0]}, r"key 1: at 9.0 s, at or after the talk's end \(4.0 s\)"),
             ({"frame": 60, "rotations": {"right_hand": [1, 0, 0, 0]}}, "key 1: unknown SMPL-X joint 'right_hand'"),
             ({"frame": 60, "rotations": {"right_wrist": [2, 0, 0, 0]}}, "must be a unit quaternion"),
             ({"frame": 60, "rotations": {"pelvis": [1, 0, 0, 0]}}, "a keyed 'pelvis' rotation needs the 'translation' too"),
             ({"time": 1.0, "frame": 30, "translation": [0, 0, 0]}, "give 'time' \\(seconds\\) or 'frame'")]
    for key, message in cases:
        with pytest.raises(ValueError, match=message):
            ft.generate(talk(keys=[key]), **STEPS)
    with pytest.raises(ValueError, match="key 2: at 2.01 s is within one model frame"):
        ft.generate(talk(keys=[{"time": 2.0, "translation": [0, 0, 0]}, {"time": 2.01, "translation": [0, 0, 0]}]), **STEPS)


def test_a_key_of_the_root_alone_moves_the_pelvis_there():
    rest_pelvis = np.asarray(ft.smplx_skeleton().rest)[0]
    free = ft.generate(talk(), **STEPS)
    wanted = free["translation"][KEY_FRAME] + [0.4, 0.0, 0.3]  # 0.5 m from where the take stands
    keyed = ft.generate(talk(keys=[{"frame": KEY_FRAME, "translation": [float(v) for v in wanted]}]), **STEPS)
    assert np.linalg.norm(keyed["joints"][KEY_FRAME, 0] - (wanted + rest_pelvis)) < 0.02
    assert np.linalg.norm(keyed["translation"][KEY_FRAME] - wanted) < 0.02
    assert keyed["report"]["keys"][0]["joints"] == 0 and keyed["report"]["keys"][0]["root_waypoint"]


def test_a_keyed_root_just_after_a_clip_handover_moves_there_smoothly():
    """Clips hand over between segments; a key two model rows into the second clip is still reached
    over a second of rows, not in one frame (the steering holds emitted rows back to correct them)."""
    timeline = {"fps": 30, "seed": 3, "segments": [{"start": 0.0, "end": 5.0, "text": "a person waves"},
                                                   {"start": 5.0, "end": 10.0, "text": "a person claps"}]}
    free = ft.generate(timeline, **STEPS)
    handover = free["report"]["clips"][1]["start_frame"] + 20  # the first row the second clip emits
    row = handover + 2 + handover % 2  # an even row: an exact output frame at 30 fps
    frame = row * 3 // 2
    wanted = free["translation"][frame] + [0.3, 0.0, 0.2]
    timeline["keys"] = [{"frame": frame, "translation": [float(v) for v in wanted]}]
    keyed = ft.generate(timeline, **STEPS)
    rest_pelvis = np.asarray(ft.smplx_skeleton().rest)[0]
    assert np.linalg.norm(keyed["joints"][frame, 0] - (wanted + rest_pelvis)) < 0.02
    steps = np.linalg.norm(np.diff(keyed["joints"][:, 0, [0, 2]], axis=0), axis=1)
    free_steps = np.linalg.norm(np.diff(free["joints"][:, 0, [0, 2]], axis=0), axis=1)
    print(f"largest pelvis step per frame: keyed {steps.max():.3f} m, free {free_steps.max():.3f} m")
    assert steps.max() < free_steps.max() + 0.03  # 0.36 m moved over ≥ 1 s, not in a jump
    assert keyed["report"]["arrivals"][0]["rows_corrected_at_the_end"] >= 20


def test_keys_one_model_frame_apart_are_accepted():
    timeline = {"fps": 20, "seed": 1, "segments": [{"start": 0.0, "end": 4.0, "text": "a person waves"}],
                "keys": [{"frame": f, "rotations": {"right_elbow": [1.0, 0.0, 0.0, 0.0]}} for f in (2, 3, 40, 41)]}
    assert len(ft.load_timeline(timeline)["keys"]) == 4
