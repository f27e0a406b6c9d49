"""A generation running on a worker thread, polled from Blender's main thread.

Blender's API is not thread-safe, so the worker only calls the native `generate` (which releases
the GIL) and records progress; the main thread reads `stage`/`fraction` from a modal timer and
applies the result itself. Cancel sets the native CancelFlag, which stops after the current
denoising step (the native call then raises KeyboardInterrupt, recorded as CANCELLED).
"""
from __future__ import annotations

import threading
import time

RUNNING, DONE, FAILED, CANCELLED = "RUNNING", "DONE", "FAILED", "CANCELLED"


class GenerationJob:
    def __init__(self, run, cancel_flag):
        """`run(progress, cancel_flag)` does the work; progress(stage, fraction) may be called from it."""
        self._run = run
        self._cancel_flag = cancel_flag
        self._lock = threading.Lock()
        self.state = RUNNING
        self.stage = "starting"
        self.fraction = 0.0
        self.result = None
        self.error = ""
        self.started = time.monotonic()
        self._thread = threading.Thread(target=self._work, name="freetalker-generate", daemon=True)

    def start(self) -> "GenerationJob":
        self._thread.start()
        return self

    def _progress(self, stage, fraction):
        with self._lock:
            self.stage, self.fraction = str(stage), float(fraction)

    def _work(self):
        try:
            result = self._run(self._progress, self._cancel_flag)
        except KeyboardInterrupt:
            state, result, error = CANCELLED, None, "cancelled"
        except Exception as e:  # reported to the user as text, never as a traceback
            state, result, error = FAILED, None, str(e) or type(e).__name__
        else:
            state, error = DONE, ""
            if self._cancel_flag.is_set():  # cancelled after the last step: honour the user's Esc
                state, result, error = CANCELLED, None, "cancelled"
        with self._lock:
            self.result, self.error, self.state = result, error, state

    def cancel(self):
        self._cancel_flag.set()

    @property
    def finished(self) -> bool:
        with self._lock:
            return self.state != RUNNING

    def wait(self, timeout=None) -> bool:
        self._thread.join(timeout)
        return not self._thread.is_alive()

    def status_text(self) -> str:
        with self._lock:
            elapsed = time.monotonic() - self.started
            return f"FreeTalker: {self.stage} {100 * self.fraction:.0f}% ({elapsed:.0f} s) — Esc cancels"
