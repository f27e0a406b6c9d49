import os

import pytest

from freetalker_blender.core import segments as rules, timeline
from freetalker_blender.core.segments import Segment


def messages(problems, severity="error"):
    return [str(p) for p in problems if p.severity == severity]


def test_valid_list_has_no_errors(tmp_path):
    wav = tmp_path / "a.wav"
    wav.write_bytes(b"RIFF")
    segs = [Segment(1, 100, "waves"), Segment(100, 200, "", str(wav), 1.5, 0.0)]
    assert rules.errors(rules.validate(segs, 24, origin_frame=1)) == []


def test_each_bad_field_is_named_with_the_segment_number(tmp_path, ft):
    segs = [Segment(10, 10, "bows"),                                          # empty range
            Segment(0, 50, "waves", gamma=12.0),                              # before origin, bad gamma
            Segment(60, 90, audio=str(tmp_path / "missing.wav"), audio_offset=-1.0),
            Segment(80, 120, "walks", seed=-3)]                               # overlaps segment 3
    errors = messages(rules.validate(segs, 30, origin_frame=1, gamma_range=(ft.GAMMA_MIN, ft.GAMMA_MAX)))
    assert "segment 1: ends at frame 10, not after its start 10" in errors
    assert any(e.startswith("segment 2: starts at frame 0, before the scene's start frame 1") for e in errors)
    assert "segment 2: γ must be in [0, 10], got 12" in errors
    assert "segment 3: the audio offset must be >= 0 s, got -1" in errors
    assert any(e.startswith("segment 3: audio file") and "missing.wav" in e for e in errors)
    assert "segment 4: the seed must be a non-negative integer, got -3" in errors
    assert "segment 4: frames [80, 120) overlap segment 3 [60, 90)" in errors


def test_timeline_level_problems():
    assert messages(rules.validate([], 24)) == ["timeline: no segments: add one from the frame range, a sound strip "
                                                "or by hand"]
    assert any("frame rate" in m for m in messages(rules.validate([Segment(0, 10, "x")], 0)))


def test_warnings_for_unknown_words_and_idle_segments():
    found = rules.validate([Segment(0, 50, "a zorblax waves"), Segment(50, 90)], 24,
                           unknown_words=lambda text: [w for w in text.split() if w == "zorblax"])
    assert rules.errors(found) == []
    warnings = messages(found, "warning")
    assert warnings == ["segment 1: the model has never seen: zorblax",
                        "segment 2: no text and no audio: generated as an idle stretch"]
    assert found[0].words == ["zorblax"]


def test_native_messages_number_segments_as_the_list_does(ft):
    timeline = {"fps": 24, "segments": [{"start_frame": 0, "end_frame": 48, "text": "waves", "txt": "typo"}]}
    with pytest.raises(ValueError, match=r"^timeline: segment 1: unknown key 'txt'"):
        ft.load_timeline(timeline)


def test_build_timeline_frames_relative_to_the_origin(tmp_path):
    segs = [Segment(11, 71, "  waves  ", seed=4), Segment(71, 131, "", "/abs/a.wav", 2.0, 0.0)]
    t = timeline.build_timeline(segs, 30.0, origin_frame=11, seed=9)
    assert t == {"fps": 30.0, "seed": 9, "segments": [
        {"start_frame": 0, "end_frame": 60, "gamma": 1.0, "text": "waves", "seed": 4},
        {"start_frame": 60, "end_frame": 120, "gamma": 0.0, "audio": "/abs/a.wav", "audio_offset": 2.0}]}
    assert timeline.timeline_frames(segs, 11) == 120


def test_built_timeline_passes_the_native_validation(ft, tmp_path):
    wav = tmp_path / "s.wav"
    wav.write_bytes(b"RIFF")
    segs = [Segment(1, 61, "waves"), Segment(61, 121, "", str(wav), 0.5, 0.0)]
    native = ft.load_timeline(timeline.build_timeline(segs, 24.0, origin_frame=1))
    assert native is not None
    with pytest.raises(ValueError, match="segment 1"):
        ft.load_timeline(timeline.build_timeline([Segment(1, 61), Segment(31, 91)], 24.0, origin_frame=1))


def test_transition_regions_are_the_blended_frames_between_different_segments():
    report = [{"seconds": 4.0, "begin": 2.5, "end": 4.5, "before": 0, "after": 0},  # inside segment 1: a seam
              {"seconds": 8.0, "begin": 6.5, "end": 8.5, "before": 0, "after": -1},
              {"seconds": 12.0, "begin": 10.5, "end": 12.5, "before": -1, "after": 1}]
    assert timeline.transition_regions(report, 24.0, origin_frame=5) == [(161, 209, 0, -1), (257, 305, -1, 1)]
    assert timeline.transition_regions([], 24.0) == []


def test_segments_from_the_native_loader_land_on_the_scene_frames(ft, tmp_path):
    """The native loader normalises to seconds (frames at the timeline's fps); one conversion gives scene frames."""
    (tmp_path / "talk.wav").write_bytes(b"RIFF")
    data = {"fps": 20, "segments": [{"start": 0.0, "end": 2.5, "text": "bows", "seed": 3},
                                    {"start_frame": 50, "end_frame": 90, "audio": "talk.wav", "audio_offset": 1.0,
                                     "gamma": 0}]}
    loaded = ft.load_timeline(data, str(tmp_path))
    segs = timeline.segments_from_seconds(loaded, 20.0, origin_frame=1)
    assert (segs[0].start_frame, segs[0].end_frame, segs[0].text, segs[0].seed) == (1, 51, "bows", 3)
    assert segs[1].audio == os.path.join(str(tmp_path), "talk.wav") and segs[1].gamma == 0.0
    assert (segs[1].start_frame, segs[1].end_frame, segs[1].audio_offset) == (51, 91, 1.0)
    # The same timeline in a 24-fps scene: the seconds stay, the frames follow the scene (1.5 s → 36, not 45).
    seconds = ft.load_timeline({"fps": 24, "segments": [{"start": 0.0, "end": 1.5}, {"start": 1.5, "end": 4.0}]})
    assert [(s.start_frame, s.end_frame) for s in timeline.segments_from_seconds(seconds, 24.0, 1)] == \
        [(1, 37), (37, 97)]


def test_seconds_to_frame_rounds_halves_up():
    assert [timeline.seconds_to_frame(t, 24.0) for t in (0.0, 1 / 48, 1.5, 2.0 - 1e-12)] == [0, 1, 36, 48]
