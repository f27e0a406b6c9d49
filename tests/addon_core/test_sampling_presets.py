"""The Steps presets (core/sampling_presets.py): which model, steps and sampler a Generate runs with.

The model files here are the bundled tiny model with their card rewritten the way `freetalker train
--distill-from` writes a student's (card.distillation); only the card decides the choice."""
import os
import shutil

from freetalker_blender.core import sampling_presets
from model_cards import TINY_MODEL, student_card, tiny_model_with_distillation


def test_draft_with_the_default_model_runs_the_bundled_draft_model_at_its_steps(tmp_path):
    default = tiny_model_with_distillation(tmp_path / "default.ftm")
    draft = tiny_model_with_distillation(tmp_path / "draft.ftm", student_card("default.ftm", steps=8))
    chosen = sampling_presets.choose("DRAFT", default, "ddpm", 100, default)
    assert chosen == sampling_presets.Sampling(draft, 8, "ddim", True)
    # Final and Custom keep the default model and the chosen sampler.
    assert sampling_presets.choose("FINAL", default, "ddpm", 100, default) == \
        sampling_presets.Sampling(default, 1000, "ddpm", False)
    assert sampling_presets.choose("CUSTOM", default, "ddim", 37, default) == \
        sampling_presets.Sampling(default, 37, "ddim", False)


def test_a_draft_model_distilled_from_another_teacher_is_not_used(tmp_path):
    default = tiny_model_with_distillation(tmp_path / "default.ftm")
    tiny_model_with_distillation(tmp_path / "draft.ftm", student_card("someone-else.ftm"))
    assert sampling_presets.choose("DRAFT", default, "ddpm", 100, default) == \
        sampling_presets.Sampling(default, 50, "ddpm", False)


def test_without_a_draft_model_draft_is_50_steps_of_the_chosen_sampler(tmp_path):
    default = tiny_model_with_distillation(tmp_path / "default.ftm")
    assert sampling_presets.choose("DRAFT", default, "ddim", 100, default) == \
        sampling_presets.Sampling(default, 50, "ddim", False)
    shutil.copy(TINY_MODEL, tmp_path / "draft.ftm")  # a draft.ftm that is not distilled: ignored too
    assert sampling_presets.choose("DRAFT", default, "ddpm", 100, default).model == default


def test_a_chosen_distilled_model_runs_at_its_own_setting_and_others_ignore_the_draft(tmp_path):
    default = tiny_model_with_distillation(tmp_path / "default.ftm")
    tiny_model_with_distillation(tmp_path / "draft.ftm", student_card("default.ftm"))
    mine = tiny_model_with_distillation(tmp_path / "mine-fast.ftm", student_card("mine.ftm", steps=6))
    assert sampling_presets.choose("DRAFT", mine, "ddpm", 100, default) == \
        sampling_presets.Sampling(mine, 6, "ddim", True)
    other = tiny_model_with_distillation(tmp_path / "mine.ftm")
    assert sampling_presets.choose("DRAFT", other, "ddpm", 100, default) == \
        sampling_presets.Sampling(other, 50, "ddpm", False)


def test_a_draft_model_that_asks_for_smoothing_gets_it(tmp_path):
    default = tiny_model_with_distillation(tmp_path / "default.ftm")
    card = student_card("default.ftm", steps=10)
    card["sampling"]["smoothing"] = 0.6
    draft = tiny_model_with_distillation(tmp_path / "draft.ftm", card)
    assert sampling_presets.choose("DRAFT", default, "ddpm", 100, default) == \
        sampling_presets.Sampling(draft, 10, "ddim", True, 0.6)
    assert sampling_presets.choose("FINAL", default, "ddpm", 100, default).smoothing == 0.0
    card["sampling"]["smoothing"] = -1
    assert sampling_presets.distilled_setting(tiny_model_with_distillation(tmp_path / "odd.ftm", card)) is None


def test_unreadable_or_malformed_cards_fall_back_to_50_steps(tmp_path):
    default = tiny_model_with_distillation(tmp_path / "default.ftm")
    broken = tmp_path / "broken.ftm"
    broken.write_text("not a model")
    assert sampling_presets.distilled_setting(str(broken)) is None
    odd = tiny_model_with_distillation(tmp_path / "odd.ftm", {"teacher": "default.ftm", "sampling": {"steps": "ten"}})
    assert sampling_presets.distilled_setting(odd) is None
    assert sampling_presets.choose("DRAFT", odd, "ddpm", 100, default).steps == 50


def test_draft_runs_the_few_step_setting_the_card_names_with_its_eta(tmp_path):
    measured = {"steps": 10, "method": "ddim", "eta": 0.8}   # as tools/make_model_card.py --draft-sampling writes it
    default = tiny_model_with_distillation(tmp_path / "default.ftm", draft_sampling=measured)
    chosen = sampling_presets.choose("DRAFT", default, "ddpm", 100, default)   # whatever the Sampler setting
    assert chosen == sampling_presets.Sampling(default, 10, "ddim", False, eta=0.8, card_setting=True)
    assert sampling_presets.choose("FINAL", default, "ddpm", 100, default) == \
        sampling_presets.Sampling(default, 1000, "ddpm", False)   # Final and Custom: η 0, the chosen sampler
    # A distilled draft model beside the default is its own setting and comes first.
    draft = tiny_model_with_distillation(tmp_path / "draft.ftm", student_card("default.ftm", steps=8))
    assert sampling_presets.choose("DRAFT", default, "ddpm", 100, default) == \
        sampling_presets.Sampling(draft, 8, "ddim", True)


def test_a_malformed_draft_setting_falls_back_to_50_steps(tmp_path):
    default = tiny_model_with_distillation(tmp_path / "default.ftm")
    for i, odd in enumerate(({"steps": 0, "method": "ddim"}, {"steps": 10, "method": "plms"}, {"steps": 10, "eta": 1.5},
                             {"steps": 10, "method": "ddpm", "eta": 0.8}, {"steps": "10"}, [10, "ddim", 0.8])):
        model = tiny_model_with_distillation(tmp_path / f"odd{i}.ftm", draft_sampling=odd)
        assert sampling_presets.card_draft_setting(model) is None, odd
        assert sampling_presets.choose("DRAFT", model, "ddim", 100, default) == \
            sampling_presets.Sampling(model, 50, "ddim", False), odd
