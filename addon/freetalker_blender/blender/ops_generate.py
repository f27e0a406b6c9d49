"""The Generate operator: native generation on a worker thread, progress in the status bar, Esc cancels.

From a script or in background mode (`blender -b`, where timers never fire) `execute()` runs the
same steps synchronously. Either way the scene only changes when the motion is complete.
"""
from __future__ import annotations

import bpy

from ..core.generation_job import CANCELLED, DONE, GenerationJob
from . import compat, generate, native, takes

_running = {"job": None}  # at most one generation at a time, across windows


def _progress_printer(stage, fraction):
    print(f"FreeTalker: {stage} {100 * fraction:.0f}%", flush=True)


class FREETALKER_OT_generate(bpy.types.Operator):
    """Generate the speaker's motion for the segment list onto the rig, as a new action"""
    bl_idname = "freetalker.generate"
    bl_label = "Generate"
    bl_options = {"REGISTER", "UNDO"}

    segment: bpy.props.IntProperty(
        name="Segment", default=-1, min=-1, options={"HIDDEN", "SKIP_SAVE"},
        description="Sample only this segment (its position in the list) again, against the current take")

    @classmethod
    def poll(cls, context):
        return _running["job"] is None and len(context.scene.freetalker.segments) > 0

    def _regenerate(self):
        return None if self.segment < 0 else self.segment

    def execute(self, context):
        try:
            action = generate.generate_now(context.scene, progress=_progress_printer if bpy.app.background else None,
                                           warn=lambda text: self.report({"WARNING"}, text),
                                           regenerate=self._regenerate())
        except generate.GenerationError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        except KeyboardInterrupt:
            self.report({"WARNING"}, "generation cancelled; the scene is unchanged")
            return {"CANCELLED"}
        self.report({"INFO"}, f"{action.name}: {context.scene.freetalker.last_report}")
        return {"FINISHED"}

    def invoke(self, context, event):
        if bpy.app.background:
            return self.execute(context)
        try:
            request = generate.gather(context.scene, regenerate=self._regenerate())
        except generate.GenerationError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        for warning in request.warnings:
            self.report({"WARNING"}, warning)
        ft = native.load_engine()
        self._request = request
        self._job = GenerationJob(lambda progress, cancel: generate.run(request, progress, cancel), ft.CancelFlag())
        _running["job"] = self._job.start()
        wm = context.window_manager
        self._timer = wm.event_timer_add(0.1, window=context.window)
        wm.progress_begin(0, 100)
        wm.modal_handler_add(self)
        self._show(context, self._job.status_text())
        return {"RUNNING_MODAL"}

    def modal(self, context, event):
        if event.type == "ESC" and event.value == "PRESS":
            self._job.cancel()
            self._show(context, "FreeTalker: cancelling after the current step…")
            return {"RUNNING_MODAL"}
        if event.type != "TIMER":
            return {"PASS_THROUGH"}  # the UI stays usable while the worker runs
        if not self._job.finished:
            context.window_manager.progress_update(int(100 * self._job.fraction))
            self._show(context, self._job.status_text())
            return {"PASS_THROUGH"}
        self._finish(context)
        if self._job.state == CANCELLED:
            self.report({"WARNING"}, "generation cancelled; the scene is unchanged")
            return {"CANCELLED"}
        if self._job.state != DONE:
            self.report({"ERROR"}, f"generation failed: {self._job.error}")
            return {"CANCELLED"}
        try:
            action = generate.apply(context.scene, self._request, self._job.result,
                                    warn=lambda text: self.report({"WARNING"}, text))
        except generate.GenerationError as e:
            self.report({"ERROR"}, str(e))
            return {"CANCELLED"}
        self.report({"INFO"}, f"{action.name}: {context.scene.freetalker.last_report}")
        return {"FINISHED"}

    def cancel(self, context):  # Blender calls this when the window closes mid-run
        self._job.cancel()
        self._job.wait(5.0)
        self._finish(context)

    def _finish(self, context):
        wm = context.window_manager
        wm.event_timer_remove(self._timer)
        wm.progress_end()
        self._show(context, None)
        _running["job"] = None

    @staticmethod
    def _show(context, text):
        if context.workspace is not None:
            context.workspace.status_text_set(text)
        if context.area is not None:
            context.area.header_text_set(text)
        for area in context.screen.areas if context.screen else []:
            area.tag_redraw()


class FREETALKER_OT_cancel(bpy.types.Operator):
    """Stop the running generation after its current step (the scene stays as it was)"""
    bl_idname = "freetalker.cancel"
    bl_label = "Cancel Generation"

    @classmethod
    def poll(cls, context):
        return _running["job"] is not None

    def execute(self, context):
        _running["job"].cancel()
        return {"FINISHED"}


class FREETALKER_OT_regenerate_segment(bpy.types.Operator):
    """Sample the selected segment again with a new seed (its own seed goes up by one), keeping the rest of
    the current take frame for frame; the result is a new take"""
    bl_idname = "freetalker.regenerate_segment"
    bl_label = "Regenerate Segment"
    bl_options = {"REGISTER", "UNDO"}

    @classmethod
    def poll(cls, context):
        settings = context.scene.freetalker
        rig = settings.target
        return (_running["job"] is None and 0 <= settings.active_segment < len(settings.segments)
                and rig is not None and takes.result_of(compat.current_action(rig)) is not None)

    def invoke(self, context, event):
        self._new_seed(context)
        return bpy.ops.freetalker.generate("INVOKE_DEFAULT", segment=context.scene.freetalker.active_segment)

    def execute(self, context):
        self._new_seed(context)
        return bpy.ops.freetalker.generate("EXEC_DEFAULT", segment=context.scene.freetalker.active_segment)

    @staticmethod
    def _new_seed(context):
        settings = context.scene.freetalker
        item = settings.segments[settings.active_segment]
        seed = item.seed if item.use_seed else settings.seed
        item.use_seed, item.seed = True, (seed + 1) % (2 ** 31)


def is_running() -> bool:
    return _running["job"] is not None


def job_status() -> str:
    job = _running["job"]
    return job.status_text() if job is not None else ""


def job_fraction() -> float:
    job = _running["job"]
    return job.fraction if job is not None else 0.0


classes = (FREETALKER_OT_generate, FREETALKER_OT_regenerate_segment, FREETALKER_OT_cancel)


def register():
    for cls in classes:
        bpy.utils.register_class(cls)


def unregister():
    job = _running["job"]
    if job is not None:
        job.cancel()
        job.wait(5.0)
        _running["job"] = None
    for cls in reversed(classes):
        bpy.utils.unregister_class(cls)
