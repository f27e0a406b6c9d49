"""The Gestures setting (core/gesture_styles.py): the speech guidance and smoothing a Generate runs with."""
import pytest

from freetalker_blender.core import gesture_styles


def test_as_trained_adds_nothing_and_keeps_a_distilled_models_smoothing():
    assert gesture_styles.sampling_options("AS_TRAINED") == gesture_styles.GestureStyle(1.0, 0.0, 0.0)
    assert gesture_styles.sampling_options("AS_TRAINED", 0.6) == gesture_styles.GestureStyle(1.0, 0.0, 0.6)


def test_lively_is_the_default_and_smooths_the_speech_whatever_the_model_asks_of_the_whole():
    lively = gesture_styles.sampling_options(gesture_styles.DEFAULT)
    assert gesture_styles.DEFAULT == "LIVELY"
    assert lively.speech_guidance > 1 and lively.speech_smoothing > 0 and lively.smoothing == 0
    assert gesture_styles.sampling_options("LIVELY", 0.6) == gesture_styles.GestureStyle(
        lively.speech_guidance, lively.speech_smoothing, 0.6)


def test_lively_is_what_the_engine_does_when_nothing_is_set(ft):
    """The add-on's default and `freetalker generate`'s (ft.DEFAULT_SPEECH_*) are the same setting."""
    lively = gesture_styles.STYLES["LIVELY"]
    assert (lively.speech_guidance, lively.speech_smoothing) == (ft.DEFAULT_SPEECH_GUIDANCE, ft.DEFAULT_SPEECH_SMOOTHING)


def test_an_unknown_style_is_named():
    with pytest.raises(ValueError, match="unknown style 'WILD'"):
        gesture_styles.sampling_options("WILD")
