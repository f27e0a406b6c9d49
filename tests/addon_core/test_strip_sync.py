"""Sequencer strips → segment list (core/strip_sync.py): moves, trims, splits, duplicates, deletions."""
import itertools

import pytest

from freetalker_blender.core.segments import Segment
from freetalker_blender.core.strip_sync import AUDIO_PART, TEXT_PART, StripState, reconcile

FPS = 24.0


def ids():
    counter = itertools.count(1)
    return lambda: f"new{next(counter)}"


def text_strip(key, uid, start, end, written=None, text="waves", retyped=None):
    ws, we = written or (start, end)
    return StripState(key, uid, TEXT_PART, start, end, ws, we, text, written_text=text if retyped is None else retyped)


def sound_strip(key, uid, start, end, written, offset=0, written_offset=0):
    return StripState(key, uid, AUDIO_PART, start, end, written[0], written[1], "", offset, written_offset)


def frames(result):
    return [(uid, s.start_frame, s.end_frame) for uid, s in result.segments]


def test_unchanged_strips_leave_the_list_as_it_is():
    segs = [("a", Segment(1, 49, "waves")), ("b", Segment(49, 97, "bows"))]
    strips = [text_strip(0, "a", 1, 49), text_strip(1, "b", 49, 97, text="bows")]
    result = reconcile(segs, strips, FPS, ids())
    assert [s for _, s in result.segments] == [s for _, s in segs] and not result.retag


def test_a_move_shifts_both_ends_and_a_trim_one():
    segs = [("a", Segment(1, 49, "waves")), ("b", Segment(49, 97, "bows"))]
    strips = [text_strip(0, "a", 11, 59, written=(1, 49)), text_strip(1, "b", 49, 80, written=(49, 97), text="bows")]
    assert frames(reconcile(segs, strips, FPS, ids())) == [("a", 11, 59), ("b", 49, 80)]


def test_a_sound_strip_shorter_than_its_segment_moves_it_without_shortening_it():
    segs = [("a", Segment(1, 200, audio="/s.wav", gamma=0.0))]
    strips = [sound_strip(0, "a", 11, 84, written=(1, 74))]  # the speech ends at 74, the segment at 200
    assert frames(reconcile(segs, strips, FPS, ids())) == [("a", 11, 210)]


def test_trimming_a_sound_strip_start_skips_that_much_speech():
    segs = [("a", Segment(1, 74, audio="/s.wav", audio_offset=0.5))]
    strips = [sound_strip(0, "a", 13, 74, written=(1, 74), offset=24, written_offset=12)]
    (uid, segment), = reconcile(segs, strips, FPS, ids()).segments
    assert (segment.start_frame, segment.end_frame) == (13, 74) and segment.audio_offset == pytest.approx(1.0)


def test_a_split_makes_the_right_half_a_new_segment_with_the_same_settings():
    segs = [("a", Segment(1, 97, "waves", gamma=0.7, seed=3))]
    strips = [text_strip(0, "a", 1, 49, written=(1, 97)), text_strip(1, "a", 49, 97, written=(1, 97))]
    result = reconcile(segs, strips, FPS, ids())
    assert frames(result) == [("a", 1, 49), ("new1", 49, 97)]
    assert result.retag == {1: "new1"} and result.source == {"new1": "a"}
    assert result.segments[1][1].gamma == 0.7 and result.segments[1][1].seed == 3


def test_splitting_a_speech_segment_keeps_the_speech_where_it_plays():
    segs = [("a", Segment(1, 97, "talks", audio="/s.wav", audio_offset=0.0))]
    strips = [text_strip(0, "a", 1, 49, written=(1, 97), text="talks"),
              text_strip(1, "a", 49, 97, written=(1, 97), text="talks"), sound_strip(2, "a", 1, 97, written=(1, 97))]
    result = reconcile(segs, strips, FPS, ids())
    assert frames(result) == [("a", 1, 49), ("new1", 49, 97)]
    assert result.segments[1][1].audio_offset == pytest.approx(2.0)  # 48 frames in


def test_a_duplicate_moved_elsewhere_is_a_new_segment():
    segs = [("a", Segment(1, 49, "waves"))]
    strips = [text_strip(0, "a", 1, 49), text_strip(1, "a", 100, 148, written=(1, 49))]
    assert frames(reconcile(segs, strips, FPS, ids())) == [("a", 1, 49), ("new1", 100, 148)]


def test_deleting_strips_deletes_parts_then_the_segment():
    both = Segment(1, 49, "talks", audio="/s.wav")
    segs = [("a", Segment(1, 49, "waves")), ("b", both), ("c", Segment(49, 97))]
    strips = [sound_strip(0, "b", 1, 49, written=(1, 49))]  # a's and c's strips and b's text strip deleted
    (uid, segment), = reconcile(segs, strips, FPS, ids()).segments
    assert uid == "b" and segment.text == "" and segment.audio == "/s.wav"


def test_a_text_strip_edited_in_the_sequencer_changes_the_prompt():
    segs = [("a", Segment(1, 49, "waves"))]
    (_, segment), = reconcile(segs, [text_strip(0, "a", 1, 49, text="bows deeply", retyped="waves")], FPS,
                              ids()).segments
    assert segment.text == "bows deeply"


def test_a_prompt_edited_in_the_list_wins_over_the_strip_it_was_written_to():
    segs = [("a", Segment(1, 49, "takes a bow"))]
    (_, segment), = reconcile(segs, [text_strip(0, "a", 1, 49, text="waves")], FPS, ids()).segments
    assert segment.text == "takes a bow"


def test_segments_never_shown_are_kept_and_given_an_id():
    segs = [("", Segment(1, 49, "waves")), ("gone", Segment(49, 97))]
    result = reconcile(segs, [], FPS, ids())
    assert frames(result) == [("new1", 1, 49)]


def test_moving_the_sound_strip_of_a_text_and_speech_segment_moves_it():
    segs = [("a", Segment(1, 49, "talks", audio="/s.wav"))]
    strips = [text_strip(0, "a", 1, 49, text="talks"), sound_strip(1, "a", 21, 69, written=(1, 49))]
    assert frames(reconcile(segs, strips, FPS, ids())) == [("a", 21, 69)]
