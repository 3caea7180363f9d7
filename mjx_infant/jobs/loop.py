"""The develop loop: call the jitted chunk until the schedule ends, a stop is requested, the
iterations asked for are done, or every run has failed, and tell the hooks after every chunk (as
brax's trainers call a `progress_fn`). Everything a run writes or shows happens in its hooks
(`hooks`); whether a run has failed is for its `judge` (`hooks.NonfiniteGuard`) to say."""
from __future__ import annotations

import time
from typing import Callable, NamedTuple, Protocol

import jax


class Chunk(NamedTuple):
    """What the hooks hear after each chunk."""

    iteration: int  # iterations done
    total: int  # the schedule's length
    rows: list  # rows[r][i]: run r's metrics row of the chunk's iteration i (JSON-ready)
    metrics: dict  # the chunk's metrics as host arrays, leaves (runs, chunk, ...)
    state: object  # the state after the chunk (on the devices)
    seconds: float  # this chunk's wall time
    wall: float  # the run's wall time so far
    last: bool  # the loop stops after this chunk
    failures: tuple  # failures[r]: why run r has failed, or None


class Hook(Protocol):
    def after_chunk(self, c: Chunk) -> None: ...


def drive(chunk: Callable, state, knobs, *, total: int, stop_at: int, wall: float, to_rows: Callable,
          judge: Callable[[list], tuple], hooks: list[Hook],
          stop_requested: Callable[[], bool]) -> tuple[object, int, bool, tuple]:
    """Runs chunks from `state`; returns (state, iterations done, whether a stop was requested,
    each run's failure or None). `to_rows(metrics)` turns a chunk's metrics into rows;
    `judge(rows)` gives each run's failure so far; `stop_requested()` is asked after each chunk
    (on every process: it may be a collective)."""
    it, stopping, failures = int(state.iteration[0]), False, ()
    while it < total:
        t0 = time.perf_counter()
        state, m = chunk(state, knobs)
        m = jax.device_get(m)
        dt = time.perf_counter() - t0
        wall += dt
        it = int(state.iteration[0])
        stopping = stop_requested()
        rows = to_rows(m)
        failures = judge(rows)
        last = stopping or it >= stop_at or all(f is not None for f in failures)
        event = Chunk(iteration=it, total=total, rows=rows, metrics=m, state=state, seconds=dt, wall=wall,
                      last=last, failures=failures)
        for h in hooks:
            h.after_chunk(event)
        if last:
            break
    return state, it, stopping, failures
