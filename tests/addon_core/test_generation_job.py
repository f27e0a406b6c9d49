import os
import threading

from freetalker_blender.core import generation_job

TINY_MODEL = os.path.join(os.path.dirname(__file__), "..", "..", "assets", "models", "tiny-random.ftm")


class Flag:
    def __init__(self):
        self._set = threading.Event()

    def set(self):
        self._set.set()

    def is_set(self):
        return self._set.is_set()


def test_job_reports_done_and_failed_as_text():
    def work(progress, cancel):
        progress("first take", 0.5)
        return {"frames": 3}
    job = generation_job.GenerationJob(work, Flag()).start()
    assert job.wait(10) and job.state == generation_job.DONE and job.result == {"frames": 3}
    assert job.fraction == 0.5 and job.stage == "first take"

    def broken(progress, cancel):
        raise ValueError("segment 2: audio file missing")
    job = generation_job.GenerationJob(broken, Flag()).start()
    assert job.wait(10) and job.state == generation_job.FAILED and job.error == "segment 2: audio file missing"


def test_cancelling_a_real_generation(ft):
    timeline = {"fps": 20, "segments": [{"start": 0, "end": 20, "text": "walks forward"}]}
    started = threading.Event()

    def work(progress, cancel):
        def report(stage, fraction):
            started.set()
            progress(stage, fraction)
        return ft.generate(timeline, model=TINY_MODEL, steps=200, method="ddpm", threads=1, progress=report,
                           cancel=cancel)
    job = generation_job.GenerationJob(work, ft.CancelFlag()).start()
    assert started.wait(30)
    job.cancel()
    assert job.wait(60)
    assert job.state == generation_job.CANCELLED and job.result is None
