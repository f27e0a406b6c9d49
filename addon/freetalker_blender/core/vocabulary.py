"""The text vocabulary stored in a model file, so unknown prompt words show before generating.

A `.ftm` model file is an npz archive whose `manifest.npy` holds the manifest JSON as a numpy unicode
scalar (native/include/freetalker/engine/model_file.h); the builtin text encoder keeps its vocabulary under
`text_encoder.vocabulary`. Reading it here costs milliseconds and needs no torch. Results are cached
per (path, modification time) because panels redraw often.
"""
from __future__ import annotations

import io
import json
import os
import zipfile

import numpy as np

_cache: dict = {}


def read_manifest(model_path: str) -> dict:
    """The manifest dict of a model file; ValueError naming the file when it is not one."""
    try:
        with zipfile.ZipFile(model_path) as archive:
            raw = archive.read("manifest.npy")
        manifest = json.loads(str(np.load(io.BytesIO(raw), allow_pickle=False)))
    except (OSError, KeyError, zipfile.BadZipFile, ValueError) as e:
        raise ValueError(f"{model_path}: not a FreeTalker model file ({e})") from None
    if manifest.get("format") != "freetalker-model":
        raise ValueError(f"{model_path}: not a FreeTalker model file (format {manifest.get('format')!r})")
    return manifest


def vocabulary_json(model_path: str):
    """The builtin encoder's vocabulary as JSON text, or None (CLIP encoder, unreadable file)."""
    try:
        key = (model_path, os.path.getmtime(model_path))
    except OSError:
        return None
    if key not in _cache:
        try:
            encoder = read_manifest(model_path).get("text_encoder", {})
            vocabulary = encoder.get("vocabulary") if encoder.get("type", "builtin") == "builtin" else None
            _cache[key] = json.dumps(vocabulary) if vocabulary is not None else None
        except ValueError:
            _cache[key] = None
    return _cache[key]


def lists_training_captions(model_path: str) -> bool:
    """True when the model file lists its training captions (models trained since issue 15), so the
    panel can show the nearest ones to a prompt; False for older models and unreadable files."""
    try:
        key = ("captions", model_path, os.path.getmtime(model_path))
    except OSError:
        return False
    if key not in _cache:
        try:
            _cache[key] = bool(read_manifest(model_path).get("training", {}).get("captions"))
        except ValueError:
            _cache[key] = False
    return _cache[key]


def model_card(model_path: str) -> dict:
    """The model's card ({} for a missing or unreadable file), cached like the vocabulary."""
    try:
        key = ("card", model_path, os.path.getmtime(model_path))
    except OSError:
        return {}
    if key not in _cache:
        try:
            _cache[key] = read_manifest(model_path).get("card", {})
        except ValueError:
            _cache[key] = {}
    return _cache[key]
