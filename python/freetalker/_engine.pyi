"""
FreeTalker diffusion engine (C++ on libtorch): generate motion from a timeline
"""
from __future__ import annotations
import typing
__all__: list[str] = ['CancelFlag', 'generate']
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
def generate(timeline: typing.Any, model: str = '', steps: int = 50, method: str = 'ddpm', seed: typing.Any = None, max_batch: int = 8, threads: int = 0, device: str = 'cpu', second_take: bool = True, progress: typing.Any = None, cancel: CancelFlag = None, base_dir: str = '') -> dict:
    """
    Generate a motion for a timeline (path or dict). Returns dict(fps, rotations (T, 55, 4) wxyz,
    translation (T, 3), poses (T, 165) axis-angle, joints (T, 55, 3), segment (T,), transitions (seconds
    where clips hand over), report).
    progress(stage, fraction) is called from the worker; set a CancelFlag to stop (KeyboardInterrupt).
    The GIL is released while it runs.
    """
