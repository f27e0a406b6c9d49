"""Speech features from Python and the CLI (DESIGN §6): shapes, agreement between the paths, errors."""
import os
import pathlib
import subprocess
import wave

import numpy as np
import pytest

import freetalker as ft

ROOT = pathlib.Path(__file__).resolve().parents[2]
CLI = pathlib.Path(os.environ.get("FT_BUILD_DIR", ROOT / "build")) / "bin" / "freetalker"


def write_wav(path, samples, rate):
    pcm = (np.clip(samples, -1, 1) * 32767).astype("<i2")
    with wave.open(str(path), "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(rate)
        w.writeframes(pcm.tobytes())


def test_features_of_real_speech_from_a_path_and_from_samples(shared):
    wav = shared / "data/beat/wav/4_lawrence_0_19_19.wav"
    feats = ft.audio_features(wav)
    samples, info = ft.decode_audio(wav)
    assert info["sample_rate"] == 16000 and info["source_channels"] == 1
    assert feats.dtype == np.float32
    assert feats.shape == (int(np.ceil(len(samples) / 800)), ft.AUDIO_FEATURE_DIM)
    assert np.array_equal(ft.audio_features(samples), feats)
    onset = ft.AUDIO_FEATURE_LAYOUT["onset"]
    lo, hi = ft.AUDIO_FEATURE_LAYOUT["wavlm"]
    assert 1 < feats[:, onset].sum() / (len(feats) / 20) < 10  # onsets per second
    assert not feats[:, lo:hi].any()  # no WavLM module: zeros


def test_other_sample_rates_are_resampled_to_twenty_frames_per_second(tmp_path):
    for rate in (8000, 22050, 44100, 48000):
        t = np.arange(int(2.5 * rate)) / rate
        path = tmp_path / f"tone{rate}.wav"
        write_wav(path, 0.4 * np.sin(2 * np.pi * 150 * t), rate)
        feats = ft.audio_features(path)
        assert abs(len(feats) - 50) <= 1
        pitch = ft.track_pitch(ft.decode_audio(path)[0])
        voiced = pitch["f0_hz"][pitch["f0_hz"] > 0]
        assert len(voiced) > 200 and np.all(np.abs(voiced - 150) < 3)
        # The same tone given as samples at its own rate.
        assert abs(len(ft.audio_features(0.4 * np.sin(2 * np.pi * 150 * t), sample_rate=rate)) - 50) <= 1


def test_progress_callback_and_config_overrides(shared):
    seen = []
    ft.audio_features(shared / "data/beat/wav/2_scott_0_14_14.wav", progress=seen.append)
    assert seen and seen[-1] == 1.0 and seen == sorted(seen)
    config = ft.audio_feature_config({"pitch_floor": 100.0})
    assert config["pitch_floor"] == 100.0 and config["hop"] == 800
    with pytest.raises(ValueError, match="unknown key 'pich_floor'"):
        ft.audio_feature_config({"pich_floor": 100.0})


def test_bad_audio_raises_value_error_naming_the_file(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.wav: cannot open the audio file: not found"):
        ft.audio_features(tmp_path / "missing.wav")
    notes = tmp_path / "notes.wav"
    notes.write_text("not audio at all")
    with pytest.raises(ValueError, match="notes.wav: not a readable audio file"):
        ft.audio_features(notes)
    with pytest.raises(ValueError, match="sample 3 is not finite"):
        ft.audio_features(np.array([0, 0, 0, np.nan], dtype=np.float32))


def test_cli_writes_the_feature_matrix_and_pitch(tmp_path, shared):
    out, pitch = tmp_path / "feats.npy", tmp_path / "pitch.csv"
    wav = shared / "data/beat/wav/4_lawrence_0_19_19.wav"
    r = subprocess.run([str(CLI), "audio", str(wav), "--out", str(out), "--pitch", str(pitch), "-q"],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert "onsets" in r.stdout
    assert np.array_equal(np.load(out), ft.audio_features(wav))
    rows = np.loadtxt(pitch, delimiter=",", skiprows=1)
    assert rows.shape[1] == 3 and (rows[:, 1] > 0).mean() > 0.3
    info = subprocess.run([str(CLI), "info", str(out)], capture_output=True, text=True)
    assert "1133-d audio features" in info.stdout
    bad = subprocess.run([str(CLI), "audio", str(tmp_path / "nope.flac"), "--out", str(out)], capture_output=True, text=True)
    assert bad.returncode == 1 and "nope.flac: audio file not found" in bad.stderr


def test_builtin_vocabulary_reports_unknown_words():
    vocab = ft.TextVocabulary.build(["a person walks forward", "the speaker waves"])
    assert vocab.unknown_words("The person WALKED and waved happily") == ["and", "happily"]
    assert vocab.encode("") == []
    assert ft.tokenize("Walking, walked; walks!") == ["walk", "walk", "walk"]
    back = ft.TextVocabulary.from_json(vocab.to_json())
    assert back.encode("person waves") == vocab.encode("person waves")
