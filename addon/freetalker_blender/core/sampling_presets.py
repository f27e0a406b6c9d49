"""The Steps presets as the model, steps and sampler a Generate runs with (docs/ADDON.md, "In the UI").

Draft is for quick previews. A distilled model (`freetalker train --distill-from`, docs/TRAINING.md) is
made for one setting, written in its card (`card.distillation.sampling`: steps, method and the smoothing
it was measured with), and Draft runs it there. With the bundled default model, Draft runs a draft
model beside it (`draft.ftm`, distilled from it by tools/distill_draft_model.sh) at its own setting when
there is one; none is shipped yet (docs/MODEL.md, "The draft model"). Otherwise a model whose card
names a measured draft setting (`card.draft_sampling`: steps, method and DDIM's η; the bundled default
names 10 DDIM steps at η 0.8, docs/PERFORMANCE.md) runs that. Any other model runs 50 steps of the
chosen sampler. Final is all 1000 steps of the chosen model; Custom, the steps typed in.
"""
from __future__ import annotations

import os
from dataclasses import dataclass

from .vocabulary import model_card

DRAFT_STEPS = 50      # Draft for a model that is not distilled
FINAL_STEPS = 1000    # the full chain
DRAFT_MODEL_FILE = "draft.ftm"   # beside the bundled default model


@dataclass(frozen=True)
class Sampling:
    model: str
    steps: int
    method: str        # "ddpm" | "ddim"
    distilled: bool    # the model runs at the setting it was distilled for
    smoothing: float = 0.0   # σ (20-fps frames) of the Gaussian over the finished motion its card asks for
    eta: float = 0.0         # DDIM's stochasticity in [0, 1] (0: deterministic; DDPM ignores it)
    card_setting: bool = False   # the draft setting the model's card names (card.draft_sampling)


def _steps_and_method(setting: dict):
    """A card setting's (steps, method; DDIM when unnamed), or None when either is malformed."""
    steps, method = setting.get("steps"), setting.get("method", "ddim")
    if not isinstance(steps, int) or steps < 1 or method not in ("ddpm", "ddim"):
        return None
    return steps, method


def distilled_setting(model_path: str):
    """(steps, method, smoothing) a distilled model was made for, or None (not distilled, unreadable file)."""
    sampling = (model_card(model_path).get("distillation") or {}).get("sampling") or {}
    chosen, smoothing = _steps_and_method(sampling), sampling.get("smoothing", 0.0)
    if chosen is None or not isinstance(smoothing, (int, float)) or smoothing < 0:   # the engine checks the upper bound
        return None
    return (*chosen, float(smoothing))


def card_draft_setting(model_path: str):
    """(steps, method, eta) of the draft setting the model's card names, or None (none, or malformed)."""
    setting = model_card(model_path).get("draft_sampling")
    if not isinstance(setting, dict):
        return None
    chosen, eta = _steps_and_method(setting), setting.get("eta", 0.0)
    if chosen is None or not isinstance(eta, (int, float)) or not 0 <= eta <= 1 or (chosen[1] == "ddpm" and eta != 0):
        return None
    return (*chosen, float(eta))


def bundled_draft_model(default_model_path: str):
    """The bundled draft model when it is there and distilled from the bundled default, else None."""
    draft = os.path.join(os.path.dirname(default_model_path), DRAFT_MODEL_FILE)
    if not os.path.isfile(draft) or distilled_setting(draft) is None:
        return None
    teacher = model_card(draft)["distillation"].get("teacher")
    return draft if teacher == os.path.basename(default_model_path) else None


def choose(preset: str, model_path: str, method: str, custom_steps: int, default_model_path: str) -> Sampling:
    """What a Generate with `preset` ("DRAFT" | "FINAL" | "CUSTOM") runs: `model_path` is the model the
    add-on resolved (preferences, else the bundled default), `method` the Sampler setting."""
    if preset == "FINAL":
        return Sampling(model_path, FINAL_STEPS, method, False)
    if preset != "DRAFT":
        return Sampling(model_path, int(custom_steps), method, False)
    own = distilled_setting(model_path)
    if own is not None:
        return Sampling(model_path, own[0], own[1], True, own[2])
    if os.path.abspath(model_path) == os.path.abspath(default_model_path):
        draft = bundled_draft_model(default_model_path)
        if draft is not None:
            steps, draft_method, smoothing = distilled_setting(draft)
            return Sampling(draft, steps, draft_method, True, smoothing)
    measured = card_draft_setting(model_path)
    if measured is not None:
        return Sampling(model_path, measured[0], measured[1], False, eta=measured[2], card_setting=True)
    return Sampling(model_path, DRAFT_STEPS, method, False)
