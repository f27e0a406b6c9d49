"""
FreeTalker diffusion engine (C++ on libtorch): generate motion from a timeline; text encoders
"""
from __future__ import annotations
import numpy
import os
import typing
__all__: list[str] = ['CancelFlag', 'IDLE_MODELS', 'TextModel', 'clear_model_pool', 'generate', 'idle_models', 'pretrained_text_embeddings', 'regenerate', 'text_embeddings']
class CancelFlag:
    """
    Set it to stop a running generate()
    """
    def __init__(self) -> None:
        ...
    def clear(self) -> None:
        ...
    def is_set(self) -> bool:
        ...
    def set(self) -> None:
        ...
class TextModel:
    """
    A model's text encoder and its training captions, loaded once
    """
    def __init__(self, model_path: str | os.PathLike) -> None:
        ...
    def nearest(self, prompt: str, k: int = 3) -> list[tuple[str, float]]:
        """
        [(caption, cosine)] of the k training captions nearest to the prompt, best first ([] for ∅)
        """
    def unknown_words(self, prompt: str) -> list[str]:
        ...
    @property
    def captions(self) -> list[str]:
        ...
    @property
    def encoder_type(self) -> str:
        ...
def clear_model_pool() -> None:
    """
    Forget the loaded models kept between generations (the next generate reads its .ftm again).
    """
def generate(timeline: typing.Any, model: str | os.PathLike = '', steps: int = 50, method: str = 'ddpm', eta: float = 0.0, smoothing: float = 0.0, speech_smoothing: float = 1.6, speech_guidance: float = 3.0, seed: typing.Any = None, max_batch: int = 8, threads: int = 0, device: str = 'cpu', second_take: bool = True, foot_planting: bool = True, text_guidance_from: int = 500, progress: typing.Any = None, cancel: CancelFlag = None, base_dir: str | os.PathLike = '') -> dict:
    """
    Generate a motion for a timeline (path or dict). Returns dict(fps, rotations (T, 55, 4) wxyz,
    translation (T, 3), poses (T, 165) axis-angle, joints (T, 55, 3), segment (T,), transitions (seconds
    where clips hand over), features (model frames at 20 fps, 659) float32, report).
    progress(stage, fraction) is called from the worker; set a CancelFlag to stop (KeyboardInterrupt).
    The GIL is released while it runs.
    """
def idle_models() -> int:
    """
    Loaded models waiting in the pool for the next generation.
    """
def pretrained_text_embeddings(prompts: list[str], name: str = 'all-MiniLM-L6-v2') -> numpy.ndarray[typing.Any, numpy.dtype[numpy.float32]]:
    """
    The installed pretrained sentence encoder (./setup.sh) applied to prompts: (N, 384) float32, unit rows.
    """
def regenerate(timeline: typing.Any, base: dict, segments: list[int], model: str | os.PathLike = '', steps: int = 50, method: str = 'ddpm', eta: float = 0.0, smoothing: float = 0.0, speech_smoothing: float = 1.6, speech_guidance: float = 3.0, seed: typing.Any = None, max_batch: int = 8, threads: int = 0, device: str = 'cpu', second_take: bool = True, foot_planting: bool = True, text_guidance_from: int = 500, progress: typing.Any = None, cancel: CancelFlag = None, base_dir: str | os.PathLike = '') -> dict:
    """
    Sample the timeline's segments (JSON positions) again and keep the rest of `base` (the dict an earlier
    generate returned): every frame outside the segments and their 1-s transitions is bit-identical to
    the base. Returns generate's dict; report['regenerated'] names the segments and the frame spans that
    changed. A base of another layout (fps, duration, segments) is an error naming the mismatch.
    """
def text_embeddings(model_path: str | os.PathLike, prompts: list[str]) -> numpy.ndarray[typing.Any, numpy.dtype[numpy.float32]]:
    """
    The model's text encoder applied to prompts: (N, text_dim) float32; "" (∅) gives a zero row.
    """
IDLE_MODELS: int = 2
