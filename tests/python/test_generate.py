"""Timelines and generation from Python and the CLI (DESIGN §9): validation, planning, generate, outputs."""
import json
import os
import pathlib
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

import freetalker as ft

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLI = pathlib.Path(os.environ.get("FT_BUILD_DIR", ROOT / "build")) / "bin" / "freetalker"
TINY = ROOT / "assets/models/tiny-random.ftm"


@pytest.fixture
def timeline(tmp_path, shared):
    t = {"fps": 30, "seed": 7, "segments": [
        {"start": 0.0, "end": 4.0, "text": "walks to the podium and waves"},
        {"start": 4.0, "end": 12.0, "audio": str(shared / "data/beat/wav/2_scott_0_14_14.wav"),
         "audio_offset": 10.0, "gamma": 0.0},
        {"start": 13.0, "end": 15.0, "text": "bows", "gamma": 1.0}]}
    path = tmp_path / "talk.json"
    path.write_text(json.dumps(t))
    return path


def test_timeline_validation_names_the_segment(tmp_path, timeline):
    t = ft.load_timeline(timeline)
    assert t["fps"] == 30 and len(t["segments"]) == 3
    bad = json.loads(timeline.read_text())
    bad["segments"][2]["start"] = 11.0  # overlaps the second segment
    with pytest.raises(ValueError, match="segment 3: .* overlaps segment 2"):
        ft.load_timeline(bad)
    bad = json.loads(timeline.read_text())
    bad["segments"][0]["txt"] = "typo"
    with pytest.raises(ValueError, match="segment 1: unknown key 'txt'"):
        ft.load_timeline(bad)
    plan = ft.plan_timeline(timeline)
    assert plan["total_frames"] == 300 and len(plan["frame_segment"]) == 300
    assert sum(c["length"] for c in plan["clips"]) - 20 * (len(plan["clips"]) - 1) == 300
    assert any("bows" in n or "segment 3" in n for n in plan["notes"])


def test_generate_returns_the_motion_as_numpy(timeline):
    stages = []
    m = ft.generate(timeline, model=str(TINY), steps=4, method="ddim", threads=1,
                    progress=lambda stage, fraction: stages.append((stage, fraction)))
    assert m["fps"] == 30
    assert m["rotations"].shape == (450, 55, 4) and m["translation"].shape == (450, 3)
    assert m["poses"].shape == (450, 165) and m["joints"].shape == (450, 55, 3)
    assert np.allclose(np.linalg.norm(m["rotations"], axis=-1), 1.0)
    assert list(np.unique(m["segment"])) == [-1, 0, 1, 2]
    clips = m["report"]["clips"]  # a transition 20 handshake frames into every clip after the first
    assert m["transitions"] == pytest.approx([(c["start_frame"] + 20) / 20 for c in clips[1:]])
    regions = m["report"]["transitions"]  # the blended frames: 0.5 s before the handshake, 1 s of it, 0.5 s after
    assert [t["seconds"] for t in regions] == pytest.approx(m["transitions"])
    assert [(t["begin"], t["end"]) for t in regions] == pytest.approx(
        [((c["start_frame"] - 10) / 20, (c["start_frame"] + 30) / 20) for c in clips[1:]])
    assert [(t["before"], t["after"]) for t in regions] == [(a["segment"], b["segment"]) for a, b in zip(clips, clips[1:])]
    assert m["report"]["segments"][0]["unknown_words"] == ["and"]
    assert stages[0][0] == "conditions" and stages[-1] == ("done", 1.0)
    again = ft.generate(timeline, model=str(TINY), steps=4, method="ddim", threads=1)
    assert np.array_equal(again["rotations"], m["rotations"])


def test_ddim_eta_adds_fresh_noise_reproducibly_and_is_reported(timeline):
    deterministic = ft.generate(timeline, model=str(TINY), steps=4, method="ddim", threads=1)
    stochastic = ft.generate(timeline, model=str(TINY), steps=4, method="ddim", eta=0.8, threads=1)
    again = ft.generate(timeline, model=str(TINY), steps=4, method="ddim", eta=0.8, threads=1)
    assert np.array_equal(again["rotations"], stochastic["rotations"])
    assert np.abs(stochastic["joints"] - deterministic["joints"]).max() > 1e-3
    assert (deterministic["report"]["eta"], stochastic["report"]["eta"]) == (0.0, 0.8)
    assert "eta" not in ft.generate(timeline, model=str(TINY), steps=2, threads=1)["report"]   # DDPM has none
    with pytest.raises(ValueError, match="'eta' must lie in \\[0, 1\\], got 1.5"):
        ft.generate(timeline, model=str(TINY), steps=2, method="ddim", eta=1.5, threads=1)


def test_smoothing_calms_jitter_and_a_distilled_model_asks_for_its_own(tmp_path, timeline):
    student = tmp_path / "student.ftm"
    card = tmp_path / "card.json"
    card.write_text(json.dumps({"distillation": {"teacher": "x.ftm", "substeps": 4,
                                                 "sampling": {"method": "ddim", "steps": 3, "smoothing": 0.6}}}))
    subprocess.run([str(CLI), "card", str(TINY), "--out", str(student), "--merge", str(card)], check=True,
                   capture_output=True)
    plain_speech = dict(speech_guidance=1, speech_smoothing=0)   # the whole-motion smoothing alone
    rough = ft.generate(timeline, model=str(student), steps=3, method="ddim", threads=1, **plain_speech)
    smooth = ft.generate(timeline, model=str(student), steps=3, method="ddim", smoothing=0.6, threads=1, **plain_speech)
    jerk = lambda m: np.abs(np.diff(m["features"], 3, axis=0)).mean()   # random weights: frame-to-frame noise
    assert jerk(smooth) < 0.6 * jerk(rough)
    assert smooth["report"]["smoothing"] == 0.6
    assert not [n for n in smooth["report"]["notes"] if n.startswith("sampling:")]
    assert any("distilled for 3 ddim steps with smoothing 0.6; it ran at 3 ddim steps," in n
               for n in rough["report"]["notes"]), rough["report"]["notes"]
    with pytest.raises(ValueError, match="'smoothing' must lie in"):
        ft.generate(timeline, model=str(TINY), steps=2, smoothing=-1, threads=1)


def test_speech_gestures_are_livelier_and_smoother_by_default_than_as_trained(shared):
    """The default model's gestures on speech are small and rough as trained (docs/MODEL.md); by default
    speech guidance strengthens them and speech smoothing takes the jitter off (docs/CONDITIONS.md)."""
    talk = {"fps": 20, "seed": 3, "segments": [
        {"start": 0.0, "end": 6.0, "audio": str(shared / "data/beat/wav/2_scott_0_14_14.wav"), "audio_offset": 10.0}]}
    hands = lambda m: m["joints"][:, 25:55]
    hand_speed = lambda m: np.median(np.linalg.norm(np.diff(hands(m), axis=0), axis=-1)) * m["fps"]
    hand_jerk = lambda m: np.median(np.linalg.norm(np.diff(hands(m), n=3, axis=0), axis=-1)) * m["fps"] ** 3
    # One 6-s clip's median hand speed moves by a tenth from seed to seed, so three seeds of the default's 50
    # steps are pooled. Measured with the 32522-step default: hands 0.46 -> 0.58 m/s, jerk 218 -> 74 m/s³.
    plains = [ft.generate(dict(talk, seed=seed), speech_guidance=1, speech_smoothing=0, threads=2) for seed in (3, 4, 5)]
    livelies = [ft.generate(dict(talk, seed=seed), threads=2) for seed in (3, 4, 5)]
    plain, lively = plains[0], livelies[0]
    speed = lambda runs: np.mean([hand_speed(m) for m in runs])
    jerk = lambda runs: np.mean([hand_jerk(m) for m in runs])
    assert speed(livelies) > 1.1 * speed(plains), (speed(livelies), speed(plains))
    assert jerk(livelies) < 0.5 * jerk(plains), (jerk(livelies), jerk(plains))
    report = lively["report"]
    assert (report["speech_guidance"]["scale"], report["speech_smoothing"]) == (ft.DEFAULT_SPEECH_GUIDANCE, ft.DEFAULT_SPEECH_SMOOTHING)
    assert (plain["report"]["speech_guidance"]["scale"], plain["report"]["speech_smoothing"]) == (1.0, 0.0)
    with pytest.raises(ValueError, match="'speech_guidance' must be a finite number"):
        ft.generate(talk, steps=2, speech_guidance=-1, threads=1)
    with pytest.raises(ValueError, match="'speech_smoothing' must lie in"):
        ft.generate(talk, steps=2, speech_smoothing=11, threads=1)


def test_foot_planting_holds_the_stance_foot_of_a_walk():
    """The default model's walks glide (docs/MODEL.md); foot_planting (on by default) holds the stance foot
    and is ft.plant_feet on the sampled rows."""
    walk = {"fps": 20, "seed": 1, "segments": [{"start": 0.0, "end": 6.0, "text": "a person walks forward", "gamma": 2.5}]}
    def stance_slide(m):  # per frame, the least-moving foot joint's ground step; median, m/s
        feet = m["joints"][:, [7, 8, 10, 11]][:, :, [0, 2]]
        return np.median(np.linalg.norm(np.diff(feet, axis=0), axis=-1).min(axis=1)) * m["fps"]
    loose = ft.generate(walk, steps=10, method="ddim", threads=2, foot_planting=False)
    planted = ft.generate(walk, steps=10, method="ddim", threads=2)
    assert planted["report"]["foot_planting"]["enabled"] and not loose["report"]["foot_planting"]["enabled"]
    assert stance_slide(planted) < 0.7 * stance_slide(loose), (stance_slide(planted), stance_slide(loose))  # 0.34 vs 0.55
    again, report = ft.plant_feet(ft.smplx_skeleton(), loose["features"].astype(np.float64))
    assert report["planted_steps"] == planted["report"]["foot_planting"]["planted_steps"] > 0
    np.testing.assert_allclose(again, planted["features"], atol=1e-5)
    bad = ft.FootPlantingConfig()
    bad.smoothing_frames = -1
    with pytest.raises(ValueError, match="'smoothing_frames' must lie in"):
        ft.plant_feet(ft.smplx_skeleton(), loose["features"].astype(np.float64), config=bad)


def test_more_threads_than_cores_are_capped_and_said(timeline):
    asked = (os.cpu_count() or 1) + 1000
    m = ft.generate(timeline, model=str(TINY), steps=2, method="ddim", threads=asked)
    assert any(f"{asked} asked for, capped at this machine's {os.cpu_count()}" in n for n in m["report"]["notes"])
    quiet = ft.generate(timeline, model=str(TINY), steps=2, method="ddim", threads=1)
    assert not any("capped" in n for n in quiet["report"]["notes"])


def test_generate_can_be_cancelled_from_another_thread(timeline):
    flag = ft.CancelFlag()
    threading.Timer(0.3, flag.set).start()
    with pytest.raises(KeyboardInterrupt):
        ft.generate(timeline, model=str(TINY), steps=1000, threads=1, cancel=flag)


def test_cli_writes_npz_bvh_and_report(tmp_path, timeline):
    npz, bvh, report = tmp_path / "out.npz", tmp_path / "out.bvh", tmp_path / "out.json"
    r = subprocess.run([str(CLI), "generate", str(timeline), "-o", str(npz), "-o", str(bvh), "-o", str(report),
                        "--model", str(TINY), "--steps", "4", "--method", "ddim", "--threads", "1"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "450 frames at 30 fps" in r.stdout and "unknown words" in r.stdout
    z = np.load(npz)
    assert z["poses"].shape == (450, 165) and z["trans"].shape == (450, 3)
    assert z["joints"].shape == (450, 55, 3) and z["segment"].shape == (450,)
    assert float(z["mocap_frame_rate"]) == 30
    assert ft.read_bvh(str(bvh)).num_frames == 450
    assert json.loads(report.read_text())["frames"] == 450


def test_cli_ctrl_c_stops_cleanly_and_writes_nothing(tmp_path, timeline):
    out = tmp_path / "out.npz"
    p = subprocess.Popen([str(CLI), "generate", str(timeline), "-o", str(out), "--model", str(TINY),
                          "--steps", "1000", "--threads", "1"], stderr=subprocess.PIPE, text=True)
    buffered = ""
    while "first take" not in buffered:
        chunk = p.stderr.read(64)
        assert chunk, "generate ended before the first take"
        buffered += chunk
    p.send_signal(signal.SIGINT)
    rest = p.communicate(timeout=60)[1]
    assert p.returncode == 130
    assert "nothing written" in buffered + rest
    assert not out.exists()


def test_the_loaded_model_is_kept_for_the_next_generation(timeline):
    ft.clear_model_pool()
    first = ft.generate(timeline, model=TINY, steps=2, method="ddim", threads=1)
    second = ft.generate(timeline, model=TINY, steps=2, method="ddim", threads=1)
    assert not first["report"]["model_reused"] and second["report"]["model_reused"]
    assert np.array_equal(first["rotations"], second["rotations"])  # the reused model gives the same motion
    ft.clear_model_pool()
    assert not ft.generate(timeline, model=TINY, steps=2, method="ddim", threads=1)["report"]["model_reused"]
