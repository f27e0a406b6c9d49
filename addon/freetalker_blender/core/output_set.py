"""The headless CLI's output policy, the same as the native CLI's (docs/TIMELINE.md, "The output policy").

    outputs = OutputSet([timeline_path, opened_blend, model_path, *audio_paths])   # what the run reads
    outputs.add(args.save, (".blend",), "--save")     # refused now, before any work (OutputError), when …
    ...                                               # … (generation: the long work)
    with outputs.writing() as temporary:
        bpy.ops.wm.save_as_mainfile(filepath=temporary(args.save), copy=True)
    # on leaving the block every output is renamed into place, as a set

add() refuses an output that is one of the inputs (the same file however it is spelled: links, "./",
relative paths), an extension other than what the option writes, the same output twice, an output that
is a folder, and a folder that does not exist or cannot be written. Inside writing(), each output is
written to a unique temporary beside its target (".NAME.tmp-PID-N.ext", keeping the extension so the
writers pick the right format); an exception (a failed export, KeyboardInterrupt) removes every
temporary and leaves the targets as they were.
"""
from __future__ import annotations

import contextlib
import itertools
import os

_counter = itertools.count()


class OutputError(Exception):
    pass


def _same_file(a: str, b: str) -> bool:
    try:
        return os.path.samefile(a, b)
    except OSError:  # one does not exist yet: compare the paths as the OS would resolve them
        return os.path.realpath(a) == os.path.realpath(b)


class OutputSet:
    def __init__(self, inputs):
        self._inputs = [os.fspath(p) for p in inputs if p]
        self._targets = []
        self._temporaries = {}

    @property
    def targets(self) -> list:
        return list(self._targets)

    def add(self, path, extensions, option: str) -> None:
        path = os.fspath(path)
        where = f"{option} {path}"
        if os.path.splitext(path)[1].lower() not in extensions:
            raise OutputError(f"{where}: the output must end in {' or '.join(extensions)} "
                              "(that is what this option writes)")
        for source in self._inputs:
            if _same_file(path, source):
                raise OutputError(f"{where}: this is the input file {source}; refusing to overwrite it")
        if any(_same_file(path, other) for other in self._targets):
            raise OutputError(f"{where}: the same output is named twice")
        if os.path.isdir(path):
            raise OutputError(f"{where}: is a folder, not a file")
        folder = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(folder):
            raise OutputError(f"{where}: the folder {folder} does not exist")
        if not os.access(folder, os.W_OK | os.X_OK):
            raise OutputError(f"{where}: the folder {folder} is not writable (permission denied)")
        self._targets.append(path)

    def temporary(self, target) -> str:
        """The temporary to write instead of `target` (one of the added outputs), unique per run and call."""
        target = os.fspath(target)
        if target not in self._targets:
            raise ValueError(f"{target} was not declared as an output")
        folder, name = os.path.split(os.path.abspath(target))
        stem, extension = os.path.splitext(name)
        path = os.path.join(folder, f".{stem}.tmp-{os.getpid()}-{next(_counter)}{extension}")
        self._temporaries[target] = path
        return path

    @contextlib.contextmanager
    def writing(self):
        """Yields temporary(); renames every temporary written into place when the block ends, or removes
        them all when it raises (anything, KeyboardInterrupt included)."""
        try:
            yield self.temporary
            for target, path in list(self._temporaries.items()):
                if not os.path.isfile(path):
                    raise OutputError(f"{target}: nothing was written")
            for target, path in list(self._temporaries.items()):
                try:
                    os.replace(path, target)
                except OSError as e:
                    raise OutputError(f"{target}: cannot put the output in place ({e.strerror})") from None
                del self._temporaries[target]
        finally:
            self.discard()

    def discard(self) -> None:
        """Removes every temporary still on disk (safe to call from a signal handler)."""
        for path in list(self._temporaries.values()):
            with contextlib.suppress(OSError):
                os.remove(path)
        self._temporaries.clear()
