"""FreeTalker: speech- and text-driven whole-body motion for SMPL-X speakers.

The heavy lifting is in the native core (``freetalker._native``, C++); this package re-exports it and
adds a few conveniences that default the skeleton to the bundled SMPL-X neutral one::

    import freetalker as ft
    motion = ft.read_smplx_npz("2_scott_0_1_1.npz")          # BEAT2: Y up, 30 fps
    clip = ft.resample(motion.clip, ft.MODEL_FPS)
    feats, canon = ft.encode(clip)                             # (T-1, 659) float64
    back = ft.decode(feats)                                    # DecodedMotion: clip + (T-1, 55, 3)
    ft.write_smplx_bvh("talk.bvh", ft.smplx_skeleton(), back.clip)
    speech = ft.audio_features("talk.wav")                      # (ceil(s × 20), 1133) float32
    ft.TextVocabulary.build(["a person waves"]).unknown_words("a man waves")   # ["man"]

Bad input raises ``ValueError`` with a message naming the file, field or shape at fault; a file that is
missing raises ``FileNotFoundError`` and one that may not be read ``PermissionError``. Paths are ``str`` or
``os.PathLike`` (``pathlib.Path``), never bytes; seeds are integers in [0, 2^63).
"""
from __future__ import annotations

import os

from . import _native
from ._native import (  # noqa: F401  (re-exported API)
    GAMMA_MAX,
    GAMMA_MIN,
    DEFAULT_GAMMA,
    DEFAULT_SPEECH_GUIDANCE,
    DEFAULT_SPEECH_SMOOTHING,
    MODEL_FPS,
    default_model_path,
    load_motion,
    AUDIO_FEATURE_DIM,
    AUDIO_FEATURE_LAYOUT,
    MAX_TEXT_TOKENS,
    ClipTokenizer,
    TextVocabulary,
    audio_feature_config,
    audio_features,
    clip_clean_text,
    decode_audio,
    detect_onsets,
    normalize_text,
    resample_audio,
    stem_word,
    tokenize,
    track_pitch,
    load_timeline,
    plan_timeline,
    BvhFile,
    BvhJoint,
    Canonicalization,
    DecodedMotion,
    FeatureConfig,
    FootPlantingConfig,
    MotionClip,
    Skeleton,
    SmplxModel,
    SmplxMotion,
    assets_dir,
    axis_angle_from_quat,
    bvh_world_positions,
    canonicalize,
    decode_features,
    detect_up_axis,
    encode_features,
    encode_humanml3d,
    feature_layout,
    forward_kinematics,
    matrix_from_quat,
    plant_feet,
    quat_from_axis_angle,
    quat_from_rot6d,
    read_bvh,
    read_npy,
    read_npz,
    read_smplx_npz,
    recover_from_ric,
    resample,
    rot6d_from_quat,
    slerp,
    smplx_clip_from_bvh,
    to_y_up,
    transform_world,
    write_bvh,
    write_npy,
    write_npz,
    write_smplx_bvh,
    write_smplx_npz,
)

__version__ = "0.1.0"
FEATURE_DIM = feature_layout.DIM


def smplx_skeleton() -> Skeleton:
    """The bundled SMPL-X neutral rest skeleton (55 joints, metres, Y up, facing +Z)."""
    return Skeleton.smplx_neutral()


def fk(clip: MotionClip, skeleton: Skeleton | None = None):
    """World joint positions (frames, joints, 3) of ``clip`` on ``skeleton`` (default SMPL-X neutral)."""
    return forward_kinematics(skeleton or smplx_skeleton(), clip)


def encode(clip: MotionClip, skeleton: Skeleton | None = None, config: FeatureConfig | None = None):
    """(frames-1, 659) features and the Canonicalization that maps the input into their frame."""
    return encode_features(skeleton or smplx_skeleton(), clip, config or FeatureConfig())


def decode(features, fps: float = MODEL_FPS, skeleton: Skeleton | None = None) -> DecodedMotion:
    """659-d rows back to a clip (canonical frame) and joint positions."""
    return decode_features(skeleton or smplx_skeleton(), features, fps)


def generate(timeline, model: str | os.PathLike = "", steps: int = 50, base=None, regenerate=None, **options):
    """Generate one motion for a timeline (a path to its JSON, or the dict; docs/TIMELINE.md).

    Returns a dict: fps, rotations (T, 55, 4) wxyz, translation (T, 3), poses (T, 165) axis-angle,
    joints (T, 55, 3), segment (T,), transitions (seconds where consecutive clips hand over), features
    (the model's frames at 20 fps × 659, float32) and report (per-segment frames, gamma, unknown words;
    clips; timings).
    Options: method ("ddpm"/"ddim"), eta (DDIM's stochasticity, 0 to 1), smoothing (σ in 20-fps frames of a
    Gaussian over the whole finished motion, 0 = off), speech_guidance (> 1 strengthens what speech adds
    to the upper body: livelier gestures, with more jitter; default DEFAULT_SPEECH_GUIDANCE, 1 = off) and
    speech_smoothing (σ of a Gaussian over the frames with speech only, which takes that jitter off;
    default DEFAULT_SPEECH_SMOOTHING, 0 = off; docs/CONDITIONS.md), foot_planting (a foot on the floor does not slide: the body moves over it;
    docs/MODEL.md), text_guidance_from (a γ above 1 only at network timesteps ≥ this, 1 below), seed,
    max_batch, threads, device, second_take, progress(stage, fraction), cancel
    (a CancelFlag), base_dir. The torch engine is loaded on first use.

    Regenerating segments: ``base`` = the dict an earlier generate returned and ``regenerate`` = the
    segment indices (positions in the timeline's "segments" list) to sample again (with the timeline's
    current seed, gamma and text for them). Every frame outside those segments and their 1-s transitions
    is bit-identical to the base; report["regenerated"] names the segments and the frame spans that
    changed. A base of another timeline layout raises ValueError naming the mismatch.

    The loaded model is kept for the next call (report["model_reused"]; :func:`clear_model_pool`).
    """
    from . import _engine

    if base is None and regenerate is None:
        return _engine.generate(timeline, model=model, steps=steps, **options)
    if base is None or not regenerate:
        raise ValueError("regenerating needs both base= (an earlier generate's dict) and regenerate= (segment indices)")
    segments = [regenerate] if isinstance(regenerate, int) else list(regenerate)
    return _engine.regenerate(timeline, base, segments, model=model, steps=steps, **options)


def clear_model_pool():
    """Forget the loaded models that generate keeps between calls (engine/model_pool.h): the next call
    reads its .ftm again. A model file rewritten on disk is reloaded without this."""
    from . import _engine

    _engine.clear_model_pool()


def CancelFlag():
    """A flag to stop a running :func:`generate` from another thread (raises KeyboardInterrupt there)."""
    from . import _engine

    return _engine.CancelFlag()



def text_embeddings(model_path: str | os.PathLike, prompts) -> "numpy.ndarray":
    """The model's own text encoder (builtin, minilm or clip) applied to prompts: (N, text_dim) float32.

    "" (the null text ∅) gives a zero row. A model trained with a pretrained encoder that is not
    installed raises ValueError saying how to install it (./setup.sh).
    """
    from . import _engine

    return _engine.text_embeddings(model_path, list(prompts))


def pretrained_text_embeddings(prompts, name: str = "all-MiniLM-L6-v2") -> "numpy.ndarray":
    """The installed pretrained sentence encoder applied to prompts: (N, 384) float32, rows of length 1."""
    from . import _engine

    return _engine.pretrained_text_embeddings(list(prompts), name)


def TextModel(model_path: str | os.PathLike):
    """A model's text encoder with its training captions, loaded once: ``.nearest(prompt, k)`` gives
    [(caption, cosine)] best first, ``.unknown_words(prompt)`` the words the encoder cannot read."""
    from . import _engine

    return _engine.TextModel(model_path)
