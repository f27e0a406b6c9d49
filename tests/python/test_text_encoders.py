"""Text encoders from Python and the CLI: the pretrained MiniLM encoder, any model's encoder, the
nearest training captions a prompt maps to, and the message when a model's encoder is not installed."""
import json
import os
import pathlib
import subprocess

import numpy as np
import pytest

import freetalker as ft

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLI = pathlib.Path(os.environ.get("FT_BUILD_DIR", ROOT / "build")) / "bin" / "freetalker"
GOLDEN = ROOT / "tests" / "golden" / "minilm_golden.json"


@pytest.fixture(scope="module")
def minilm_model(tmp_path_factory):
    """A tiny model trained for a few steps with the minilm encoder on a choreographer corpus."""
    work = tmp_path_factory.mktemp("minilm")
    subprocess.run([CLI, "synth", "--out", work / "data", "--clips", "12", "--seed", "2", "--speech-fraction", "0"],
                   check=True, capture_output=True)
    subprocess.run([CLI, "train", work / "data", "--model", work / "m.ftm", "--latent", "32", "--layers", "1",
                    "--heads", "2", "--ff", "64", "--frames", "120", "--batch", "2", "--steps", "2",
                    "--text-encoder", "minilm", "--threads", "1"], check=True, capture_output=True)
    return work / "m.ftm"


def test_pretrained_embeddings_match_the_golden_reference():
    golden = json.loads(GOLDEN.read_text(encoding="utf-8"))
    prompts = [c["prompt"] for c in golden["cases"]]
    e = ft.pretrained_text_embeddings(prompts)
    assert e.dtype == np.float32 and e.shape == (len(prompts), 384)
    reference = np.array([c["embedding"] for c in golden["cases"]], dtype=np.float64)
    blank = np.array([not p.strip() for p in prompts])
    assert blank.sum() == 2 and not e[blank].any()  # "" and "   " are the null text ∅ here
    assert np.abs(e[~blank] - reference[~blank]).max() < 1e-4


def test_model_embeddings_use_the_models_own_encoder(minilm_model):
    e = ft.text_embeddings(minilm_model, ["takes a bow", "bows to the audience", "walks to the left", ""])
    assert e.shape == (4, 384)
    assert not e[3].any()  # "" is the null text ∅
    assert e[0] @ e[1] > e[0] @ e[2] + 0.2
    assert np.allclose(e[:1], ft.pretrained_text_embeddings(["takes a bow"]), atol=1e-6)
    builtin = ft.text_embeddings(ft.default_model_path(), ["takes a bow"])
    assert builtin.shape[0] == 1 and builtin.dtype == np.float32


def test_text_model_lists_the_nearest_training_captions(minilm_model):
    text = ft.TextModel(minilm_model)
    assert text.encoder_type == "minilm"
    assert len(text.captions) > 10
    near = text.nearest("greets the audience with a raised hand", 3)
    assert len(near) == 3
    assert near[0][1] >= near[1][1] >= near[2][1]
    assert all(caption in text.captions for caption, _ in near)
    assert text.nearest("", 3) == []


def test_cli_text_prints_tokens_and_nearest_captions(minilm_model):
    out = subprocess.run([CLI, "text", "--model", minilm_model, "takes a bow", "-k", "2"], check=True,
                         capture_output=True, text=True).stdout
    assert "text encoder minilm → 384 values" in out
    assert "tokens: takes a bow" in out
    assert "nearest training captions:" in out


def test_a_missing_encoder_names_the_fix():
    with pytest.raises(ValueError, match="(?s)not installed.*setup.sh"):
        ft.pretrained_text_embeddings(["a"], name="no-such-encoder")


def test_a_text_frames_model_records_the_path_keeps_it_when_resumed_and_generates(minilm_model, tmp_path):
    data, model = minilm_model.parent / "data", tmp_path / "frames.ftm"
    shape = ["--latent", "32", "--layers", "1", "--heads", "2", "--ff", "64", "--frames", "120", "--batch", "2",
             "--text-encoder", "minilm", "--threads", "1"]
    subprocess.run([CLI, "train", data, "--model", model, "--steps", "2", "--text-frames", *shape],
                   check=True, capture_output=True)
    info = lambda: subprocess.run([CLI, "info", model], check=True, capture_output=True, text=True).stdout
    assert "text_frames: 1" in info()
    assert "text_frames" not in subprocess.run([CLI, "info", minilm_model], check=True, capture_output=True,
                                               text=True).stdout  # off unless asked for
    resumed = subprocess.run([CLI, "train", data, "--model", model, "--steps", "3", "--batch", "2", "--threads", "1"],
                             check=True, capture_output=True, text=True)
    assert "--text-frames are ignored" in resumed.stderr and "text_frames: 1" in info()
    talk = tmp_path / "talk.json"
    talk.write_text(json.dumps({"segments": [{"start": 0, "end": 2, "text": "a person waves"}]}))
    done = subprocess.run([CLI, "generate", talk, "-m", model, "-o", tmp_path / "out.npz", "--steps", "2",
                           "--method", "ddim", "--threads", "1"], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert np.load(tmp_path / "out.npz")["joints"].shape[0] == 60
