"""orbax checkpoints of the whole optimiser state, with detection of broken checkpoints.

A checkpoint holds the state PyTree (chains, PRNG key, temperatures, step sizes, iteration, the
stored objective terms, bests) and a small JSON `meta` (iteration, stage, wall time so far).
orbax writes each step to a temporary folder and renames it when complete, so a job killed mid-save
leaves no half step behind; a step that is committed but unreadable (a disk error, a truncated
file) is reported and the previous one is used.
"""
from __future__ import annotations

import shutil
import sys
import time
from pathlib import Path

import jax
import orbax.checkpoint as ocp


class Checkpoints:
    def __init__(self, directory: str | Path, broken: str | Path, keep: int = 3):
        """`broken`: where an unreadable step is moved (kept for inspection, never deleted)."""
        self.directory = Path(directory).absolute()
        self.broken = Path(broken).absolute()
        options = ocp.CheckpointManagerOptions(max_to_keep=keep, create=True, enable_async_checkpointing=False)
        self._manager = ocp.CheckpointManager(self.directory, item_names=("state", "meta"), options=options)

    def save(self, step: int, state, meta: dict) -> None:
        self._manager.save(step, args=ocp.args.Composite(state=ocp.args.StandardSave(state),
                                                         meta=ocp.args.JsonSave(meta)), force=True)
        self._manager.wait_until_finished()

    def steps(self) -> list[int]:
        return sorted(self._manager.all_steps())

    def restore(self, template, step: int | None = None):
        """(state, meta) of the newest readable step (or `step`), or None when there is none.
        `template` gives the tree structure, shapes, dtypes and shardings to restore onto."""
        abstract = jax.tree.map(ocp.utils.to_shape_dtype_struct, template)
        for s in ([step] if step is not None else reversed(self.steps())):
            try:
                out = self._manager.restore(s, args=ocp.args.Composite(state=ocp.args.StandardRestore(abstract),
                                                                       meta=ocp.args.JsonRestore()))
                return out.state, dict(out.meta)
            except Exception as e:  # noqa: BLE001 - any failure to read means this step is unusable
                aside = self._set_aside(s)
                print(f"mjx-infant: checkpoint step {s} in {self.directory} is unreadable "
                      f"({type(e).__name__}: {str(e)[:200]}); moved it to {aside} and trying the previous one",
                      file=sys.stderr)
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
