"""The Gestures setting (core/gesture_styles.py): the speech guidance and smoothing a Generate runs with."""
import pytest

from freetalker_blender.core import gesture_styles


def test_as_trained_adds_nothing_and_keeps_a_distilled_models_smoothing():
    assert gesture_styles.sampling_options("AS_TRAINED") == gesture_styles.GestureStyle(1.0, 0.0)
    assert gesture_styles.sampling_options("AS_TRAINED", 0.6) == gesture_styles.GestureStyle(1.0, 0.6)


def test_lively_strengthens_speech_and_smooths_at_least_as_much_as_the_model_asks():
    lively = gesture_styles.sampling_options("LIVELY")
    assert lively.speech_guidance > 1 and lively.smoothing > 0
    assert gesture_styles.sampling_options("LIVELY", 0.6).smoothing == lively.smoothing
    assert gesture_styles.sampling_options("LIVELY", 3.0).smoothing == 3.0


def test_an_unknown_style_is_named():
    with pytest.raises(ValueError, match="unknown style 'WILD'"):
        gesture_styles.sampling_options("WILD")
