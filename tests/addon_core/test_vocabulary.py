import os

import pytest

from freetalker_blender.core import vocabulary

TINY_MODEL = os.path.join(os.path.dirname(__file__), "..", "..", "assets", "models", "tiny-random.ftm")


def test_model_vocabulary_reports_unknown_words(ft):
    text = vocabulary.vocabulary_json(TINY_MODEL)
    assert text is not None
    assert ft.TextVocabulary.from_json(text).unknown_words("a person zorblaxes") == ["zorblaxes"]
    assert vocabulary.model_card(TINY_MODEL)["name"] == "tiny-random"


def test_a_file_that_is_not_a_model_is_named(tmp_path):
    bad = tmp_path / "notes.ftm"
    bad.write_text("hello")
    with pytest.raises(ValueError, match="notes.ftm: not a FreeTalker model file"):
        vocabulary.read_manifest(str(bad))
    assert vocabulary.vocabulary_json(str(bad)) is None
    assert vocabulary.vocabulary_json(str(tmp_path / "absent.ftm")) is None
