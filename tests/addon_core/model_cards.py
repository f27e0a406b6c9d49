"""Test helper: a copy of the bundled tiny model whose card says it is a distilled student, the way
`freetalker train --distill-from` writes one (card.distillation). Only the card decides the add-on's
Steps presets (core/sampling_presets.py); test_sampling_presets.py and the Blender lane's
test_draft_preset.py use it."""
import io
import json
import os
import zipfile

import numpy as np

TINY_MODEL = os.path.join(os.path.dirname(__file__), "..", "..", "assets", "models", "tiny-random.ftm")


def tiny_model_with_distillation(path, distillation=None, draft_sampling=None) -> str:
    """Writes the tiny model to `path` with card.distillation set to `distillation` and card.draft_sampling
    to `draft_sampling` (None: left out)."""
    with zipfile.ZipFile(TINY_MODEL) as source:
        members = {name: source.read(name) for name in source.namelist()}
    manifest = json.loads(str(np.load(io.BytesIO(members["manifest.npy"]), allow_pickle=False)))
    manifest.setdefault("card", {}).pop("distillation", None)
    manifest["card"].pop("draft_sampling", None)
    if distillation is not None:
        manifest["card"]["distillation"] = distillation
    if draft_sampling is not None:
        manifest["card"]["draft_sampling"] = draft_sampling
    buffer = io.BytesIO()
    np.save(buffer, np.array(json.dumps(manifest)))
    members["manifest.npy"] = buffer.getvalue()
    with zipfile.ZipFile(path, "w") as target:
        for name, data in members.items():
            target.writestr(name, data)
    return str(path)


def student_card(teacher_name: str, steps: int = 10) -> dict:
    return {"teacher": teacher_name, "sampling": {"method": "ddim", "steps": steps}, "substeps": 4}
