"""Walking to a mark (issue 19 §4, engine/arrival_steering.h): a segment's "arrive" target is reached
within 0.2 m, in the body's frame at the segment's start or in the talk's frame, with the facing asked
for, and the feet do not slide more than in the same walk without a target."""
import numpy as np
import pytest

import freetalker as ft

STEPS = dict(steps=20, method="ddim", threads=2)
PELVIS, FEET = 0, (7, 8, 10, 11)  # SMPL-X joints: pelvis; ankles and feet


def walk(end=5.0, seed=3, **arrive):
    # γ 2.5: at the default γ 1 the shipped model barely walks (docs/MODEL.md), and a mark is then reached
    # by sliding.
    segment = {"start": 0.0, "end": end, "text": "a person walks forward", "gamma": 2.5}
    segment.update(arrive)
    return {"fps": 30, "seed": seed, "segments": [segment]}


def turned(v, degrees):
    """(x, z) turned left by `degrees` about +Y."""
    a = np.radians(degrees)
    return np.array([np.cos(a) * v[0] + np.sin(a) * v[1], -np.sin(a) * v[0] + np.cos(a) * v[1]])


def ground(m, frame):
    return m["joints"][frame, PELVIS, [0, 2]]


def last_frame(m, segment=0):
    return int(np.nonzero(m["segment"] == segment)[0][-1])


def heading_degrees(m, frame):
    """Facing from the hips: +Z = 0°, turning left (towards +X) positive."""
    left_hip, right_hip = m["joints"][frame, 1], m["joints"][frame, 2]
    across = left_hip - right_hip
    forward = np.array([-across[2], across[0]])  # the left direction turned 90° right, (x, z)
    return np.degrees(np.arctan2(forward[0], forward[1]))


def foot_slide(m, begin, end):
    """Mean ground speed (m/s) of the foot joints while in contact: below their own floor (5th percentile
    of their height) + 2.5 cm at both ends of a step — eval's foot-skating contact (eval/motion_metrics.h)."""
    speeds = []
    for j in FEET:
        p = m["joints"][begin:end, j]
        low = p[:, 1] < np.percentile(p[:, 1], 5) + 0.025
        v = np.linalg.norm(np.diff(p[:, [0, 2]], axis=0), axis=1) * m["fps"]
        speeds.append(v[low[1:] & low[:-1]])
    return float(np.concatenate(speeds).mean())


def test_a_walk_arrives_at_its_mark_in_the_segments_frame():
    m = ft.generate(walk(arrive=[1.0, 2.5]), **STEPS)
    end = last_frame(m)
    reached = ground(m, end) - ground(m, 0)
    assert np.linalg.norm(reached - [1.0, 2.5]) < 0.2, reached
    (arrival,) = m["report"]["arrivals"]
    assert arrival["segment"] == 0 and arrival["arrive_in"] == "segment" and arrival["passes"] == 1
    assert arrival["rows_steered_while_sampling"] == 100 and arrival["missed_m"] < 1e-6  # all 5 s, in one clip


def test_a_facing_is_reached_and_the_talk_frame_costs_a_second_pass():
    timeline = {"fps": 30, "seed": 3, "segments": [
        {"start": 0.0, "end": 4.0, "text": "a person walks forward", "arrive": [0.0, 2.0]},
        {"start": 4.0, "end": 9.0, "text": "a person walks forward", "arrive": [2.0, 3.5], "arrive_in": "talk",
         "arrive_facing": 90}]}
    m = ft.generate(timeline, **STEPS)
    first, second = m["report"]["arrivals"]
    assert second["arrive_in"] == "talk" and second["passes"] == 2
    assert np.linalg.norm(ground(m, last_frame(m, 0)) - ground(m, 0) - [0.0, 2.0]) < 0.2
    assert np.linalg.norm(ground(m, last_frame(m, 1)) - [2.0, 3.5]) < 0.2
    assert abs(second["reached_facing"] - 90) < 1
    assert abs(heading_degrees(m, last_frame(m, 1)) - 90) < 20  # the hips: the pelvis, not just the path, turned


def test_the_feet_slide_no_more_than_in_the_same_walk_without_a_target():
    free_slides, steered_slides = [], []
    for seed in (3, 4):
        free = ft.generate(walk(seed=seed), **STEPS)
        end = last_frame(free)
        natural = ground(free, end) - ground(free, 0)
        assert np.linalg.norm(natural) > 1.0, "the free walk should walk"
        free_slides.append(foot_slide(free, 0, end))
        for degrees in (30, 90):  # the same distance, turned to the left
            mark = turned(natural, degrees)
            steered = ft.generate(walk(seed=seed, arrive=[float(mark[0]), float(mark[1])]), **STEPS)
            assert np.linalg.norm(ground(steered, end) - ground(steered, 0) - mark) < 0.2
            steered_slides.append(foot_slide(steered, 0, end))
    print(f"foot slide in contact: free {np.mean(free_slides):.3f} m/s, steered {np.mean(steered_slides):.3f} m/s")
    assert np.mean(steered_slides) <= 1.15 * np.mean(free_slides) + 0.05


def test_arrive_is_checked_when_the_timeline_is_read():
    with pytest.raises(ValueError, match=r"segment 1: 'arrive' must be \[x, z\] in metres"):
        ft.generate(walk(arrive=[1.0]), **STEPS)
    with pytest.raises(ValueError, match="'arrive_facing' given without 'arrive'"):
        ft.generate(walk(arrive_facing=90), **STEPS)


def test_the_cli_reads_marks_and_keys_from_the_timeline(tmp_path):
    import json
    import os
    import pathlib
    import subprocess
    cli = pathlib.Path(os.environ.get("FT_BUILD_DIR", pathlib.Path(__file__).resolve().parents[2] / "build")) / "bin" / "freetalker"
    timeline = walk(arrive=[0.5, 2.0])
    timeline["keys"] = [{"time": 2.0, "rotations": {"right_elbow": [0.8823, 0.0, -0.4706, 0.0]}}]
    (tmp_path / "walk.json").write_text(json.dumps(timeline))
    report = tmp_path / "out.json"
    subprocess.run([str(cli), "generate", str(tmp_path / "walk.json"), "-o", str(report), "-o", str(tmp_path / "out.npz"),
                    "--steps", "10", "--method", "ddim", "--threads", "2"], check=True, capture_output=True)
    done = json.loads(report.read_text())
    assert np.allclose(done["arrivals"][0]["reached"], [0.5, 2.0], atol=1e-3)
    assert done["keys"][0]["model_frames"] == [40, 41]
    z = np.load(tmp_path / "out.npz")
    elbow = list(ft.smplx_skeleton().names).index("right_elbow")
    q = ft.quat_from_axis_angle(z["poses"][60, 3 * elbow:3 * elbow + 3])  # the key's frame, 2.0 s at 30 fps
    assert abs(np.dot(q, [0.8823, 0.0, -0.4706, 0.0])) > 1 - 1e-4
