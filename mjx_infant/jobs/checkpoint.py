"""orbax checkpoints of the whole optimiser state, with detection of broken checkpoints.

A checkpoint holds the state PyTree (chains, PRNG key, temperatures, step sizes, iteration, the
stored objective terms, bests) and a small JSON `meta` (iteration, stage, wall time so far).
orbax writes each step to a temporary folder and renames it when complete, so a job killed mid-save
leaves no half step behind; a step that is committed but unreadable (a disk error, a truncated
file) is reported and the previous one is used. A save that fails (a full or read-only disk) is a
one-line `UsageError`; the steps saved before it stay as they were. The full errors, and what
orbax's threads log while saving, go to the run's log file (to the terminal when it cannot be
written).
"""
from __future__ import annotations

import contextlib
import io
import logging
import os
import shutil
import sys
import tempfile
import time
import traceback
from pathlib import Path

import jax
import orbax.checkpoint as ocp

from mjx_infant.errors import UsageError
from mjx_infant.jobs.runfolder import append_log


def _brief(e: BaseException) -> str:
    """An exception as a short single line (TensorStore's messages run over many lines)."""
    first = next((line.strip() for line in str(e).splitlines() if line.strip()), "")
    return f"{type(e).__name__}: {first[:160]}" if first else type(e).__name__


@contextlib.contextmanager
def _captured():
    """Collects what orbax and TensorStore say while a step is written (absl log records from
    their threads, tracebacks of callbacks printed on stderr), for the job log rather than the
    terminal."""
    buffer = io.StringIO()
    handler = logging.StreamHandler(buffer)
    absl = logging.getLogger("absl")
    propagate = absl.propagate
    absl.addHandler(handler)
    absl.propagate = False
    native = _NativeStderr()  # TensorStore's threads print some tracebacks on file descriptor 2 itself
    try:
        with contextlib.redirect_stderr(buffer):
            yield buffer
    finally:
        buffer.write(native.release())
        absl.removeHandler(handler)
        absl.propagate = propagate


class _NativeStderr:
    """File descriptor 2 sent to a temporary file until `release()`, which returns what was
    written there; a no-op where no temporary file can be made (then it stays on the terminal)."""

    def __init__(self):
        try:
            sys.stderr.flush()
            self._file = tempfile.TemporaryFile()
            self._saved = os.dup(2)
            os.dup2(self._file.fileno(), 2)
        except OSError:
            self._file = None

    def release(self) -> str:
        if self._file is None:
            return ""
        os.dup2(self._saved, 2)
        os.close(self._saved)
        self._file.seek(0)
        text = self._file.read().decode(errors="replace")
        self._file.close()
        return text


class _LateReads:
    """After a step fails to restore, TensorStore still finishes its reads on its own threads and
    reports each to the event loop that orbax has closed by then: asyncio's "Event loop is closed",
    which Python prints as an unraisable exception, at any moment after the restore. From a
    restore until its checkpoints close these go to the job's log (`route`); any other unraisable
    exception goes on to the hook that was there before."""

    log: Path | None = None
    _previous = None

    @classmethod
    def route(cls, log: Path | None) -> None:
        if sys.unraisablehook != cls._hook:  # also after a test harness put its own back
            cls._previous = sys.unraisablehook
            sys.unraisablehook = cls._hook
        cls.log = log

    @classmethod
    def _hook(cls, u) -> None:
        frames = traceback.extract_tb(u.exc_traceback)
        late = isinstance(u.exc_value, RuntimeError) and frames and "asyncio" in Path(frames[-1].filename).parts
        if late and cls.log is not None and append_log(
                cls.log, "a read of an unreadable checkpoint step, ended after its restore gave up:\n"
                + "".join(traceback.format_exception(u.exc_value))):
            return
        cls._previous(u)


class Checkpoints:
    def __init__(self, directory: str | Path, broken: str | Path, log: str | Path, keep: int = 3,
                 resume_with: str | None = None):
        """`broken`: where an unreadable step is moved (kept for inspection, never deleted); `log`:
        the log file that gets the full errors; `resume_with`: the command that continues the job
        after a failed save, or None for a run that `develop` started, whose folder goes when it
        saved nothing (then the same command starts it again)."""
        self.resume_with = resume_with
        self.directory = Path(directory).absolute()
        self.broken = Path(broken).absolute()
        self.log = Path(log).absolute()
        options = ocp.CheckpointManagerOptions(max_to_keep=keep, create=True, enable_async_checkpointing=False)
        try:
            self._manager = ocp.CheckpointManager(self.directory, item_names=("state", "meta"), options=options)
        except OSError as e:
            raise UsageError(f"cannot use the checkpoint folder {self.directory}: {_brief(e)}") from None

    def save(self, step: int, state, meta: dict) -> None:
        with _captured() as noise:
            try:
                self._manager.save(step, args=ocp.args.Composite(state=ocp.args.StandardSave(state),
                                                                 meta=ocp.args.JsonSave(meta)), force=True)
                self._manager.wait_until_finished()
                error = None
            except Exception as e:  # noqa: BLE001 - orbax and TensorStore wrap OS errors in their own types
                error = e
        if error is None:
            if noise.getvalue():
                append_log(self.log, f"while saving checkpoint step {step} in {self.directory}:\n{noise.getvalue()}")
            return
        logged = append_log(self.log, f"saving checkpoint step {step} in {self.directory} failed:\n{noise.getvalue()}"
                            + "".join(traceback.format_exception(error)))
        try:
            kept = [s for s in self.steps() if s < step]
        except Exception:  # noqa: BLE001 - the listing itself may fail on a broken disk
            kept = []
        resume = self.resume_with or f"mjx-infant resume {self.directory.parent}"
        then = (f"the last saved step is {kept[-1]}: `{resume}` goes on from it" if kept
                else "nothing was saved yet: the same command starts the run again from iteration 0"
                if self.resume_with is None else f"nothing of this run was saved yet: `{resume}` starts it from "
                "iteration 0")
        raise UsageError(f"could not save checkpoint step {step} in {self.directory} ({_brief(error)}; details "
                         f"{f'in {self.log}' if logged else 'above'}); {then} once the disk has room and can "
                         "be written") from None

    def steps(self) -> list[int]:
        return sorted(self._manager.all_steps())

    def restore(self, template, step: int | None = None):
        """(state, meta) of the newest readable step (or `step`), or None when there is none.
        `template` gives the tree structure, shapes, dtypes and shardings to restore onto."""
        abstract = jax.tree.map(ocp.utils.to_shape_dtype_struct, template)
        _LateReads.route(self.log)
        for s in ([step] if step is not None else reversed(self.steps())):
            # a step that cannot be read makes TensorStore's callbacks print tracebacks (asyncio's
            # "Event loop is closed") as its reads are cancelled: for the job log, as for a save
            with _captured() as noise:
                try:
                    out = self._manager.restore(s, args=ocp.args.Composite(
                        state=ocp.args.StandardRestore(abstract), meta=ocp.args.JsonRestore()))
                    error = None
                except Exception as e:  # noqa: BLE001 - any failure to read means this step is unusable
                    error = e
            if error is None:
                if noise.getvalue():
                    append_log(self.log, f"while restoring checkpoint step {s} in {self.directory}:\n"
                               + noise.getvalue())
                return out.state, dict(out.meta)
            aside = self._set_aside(s)
            append_log(self.log, f"checkpoint step {s} in {self.directory} is unreadable; moved it to {aside}:\n"
                       + noise.getvalue() + "".join(traceback.format_exception(error)))
            print(f"mjx-infant: checkpoint step {s} in {self.directory} is unreadable ({_brief(error)}); moved it "
                  f"to {aside} and trying the previous one (details in {self.log})", file=sys.stderr)
        return None

    def discard_after(self, step: int) -> None:
        for s in self.steps():
            if s > step:
                self._manager.delete(s)

    def _set_aside(self, step: int) -> Path:
        """Moves an unreadable step out of the manager's folder, so that replaying the run can save
        that step again."""
        aside = self.broken / f"{step}-{time.strftime('%Y%m%d-%H%M%S')}"
        aside.parent.mkdir(exist_ok=True)
        shutil.move(str(self.directory / str(step)), aside)
        self._manager.reload()
        return aside

    def close(self) -> None:
        self._manager.close()
        if _LateReads.log == self.log:
            _LateReads.route(None)
