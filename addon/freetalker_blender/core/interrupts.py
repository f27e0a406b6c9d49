"""Ctrl-C for the headless CLI, the same under `blender -b` as in a plain Python with bpy.

    with Interrupts(cancel_flag, on_abort=outputs.discard) as interrupts:
        with interrupts.generating():
            ft.generate(..., progress=..., cancel=cancel_flag)  # Ctrl-C: stops after the current step
        ...                                                   # elsewhere Ctrl-C raises KeyboardInterrupt
        with interrupts.rendering():
            bpy.ops.render.render(animation=True)             # Ctrl-C: on_abort(), then exit 130 at once

Blender in background mode has a SIGINT handler of its own that only flags a "break" for the first
Ctrl-C, so generation ran on and wrote every output. Python's handler replaces it while the CLI runs.
Handlers run only when the main thread executes Python: during generation that is the progress
callback (every denoising step), during a movie render the frame-change handlers. While generating a
Ctrl-C sets the cancel flag, so the native sampler stops cleanly; a render cannot be stopped from
Python, and an exception raised inside Blender's handlers is swallowed, so a Ctrl-C while rendering
removes the temporaries and ends the process with exit code 130. A second Ctrl-C always aborts.
"""
from __future__ import annotations

import contextlib
import os
import signal
import sys

EXIT_CODE = 130


class Interrupts:
    def __init__(self, cancel_flag, on_abort=None):
        self._flag, self._on_abort = cancel_flag, on_abort
        self._phase, self._presses, self._previous = "", 0, None

    def __enter__(self):
        self._previous = signal.signal(signal.SIGINT, self._handle)
        return self

    def __exit__(self, *_):
        # Blender's own C handler cannot be put back from Python (getsignal gives None): Python's default then
        signal.signal(signal.SIGINT, self._previous if self._previous is not None else signal.default_int_handler)
        return False

    @property
    def pressed(self) -> bool:
        return self._presses > 0

    @contextlib.contextmanager
    def generating(self):
        with self._in("generating"):
            yield

    @contextlib.contextmanager
    def rendering(self):
        with self._in("rendering"):
            yield

    @contextlib.contextmanager
    def _in(self, phase):
        self._phase = phase
        try:
            yield
        finally:
            self._phase = ""
        if self._presses:  # pressed while a phase that does not raise ran to its end
            raise KeyboardInterrupt

    def _handle(self, _signum, _frame):
        self._presses += 1
        if self._phase == "generating" and self._presses == 1:
            self._flag.set()
            print("freetalker: Ctrl-C: stopping after the current step (press again to abort)", file=sys.stderr,
                  flush=True)
            return
        if self._phase == "rendering":
            if self._on_abort is not None:
                self._on_abort()
            print("freetalker: cancelled", file=sys.stderr, flush=True)
            os._exit(EXIT_CODE)  # noqa: SLF001 — the only way out of a render that Python cannot stop
        raise KeyboardInterrupt
