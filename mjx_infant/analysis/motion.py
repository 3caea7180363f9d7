"""How far and how cheaply the body moves: forward speed, body lengths per second, the cost of
transport, and fall times. Pure NumPy."""
from __future__ import annotations

import numpy as np

from mjx_infant.analysis.contacts import drop_transient


def speed(time, base) -> float:
    """Mean forward speed [m/s]: x displacement of ``base`` (T, 3) over the trace's duration,
    ``(x[-1] - x[0]) / (t[-1] - t[0])``; NaN for a zero-length trace."""
    t = np.asarray(time, dtype=float).reshape(-1)
    x = np.asarray(base, dtype=float).reshape(t.size, -1)[:, 0]
    dt = t[-1] - t[0] if t.size else 0.0
    return float((x[-1] - x[0]) / dt) if dt > 0 else np.nan


def window_speed(time, base, transient: float) -> float:
    """`speed` over the samples after the start transient; NaN when none are left."""
    t, b = drop_transient(time, base, transient=transient)
    return speed(t, b) if t.size else np.nan


def measures(time, base, transient: float) -> tuple[dict, dict]:
    """``(values, reasons)`` of the trace's motion: ``speed_m_per_s``, `window_speed`."""
    v = window_speed(time, base, transient)
    return {"speed_m_per_s": v}, {"speed_m_per_s": None if np.isfinite(v) else "no time elapses after the transient"}


def body_lengths_per_second(speed, body_length):
    """Speed in body lengths per second: ``speed / body_length`` (scalars or arrays)."""
    out = np.asarray(speed, dtype=float) / body_length
    return float(out) if out.ndim == 0 else out


def cost_of_transport(energy, mass, distance, g: float = 9.81):
    """Dimensionless cost of transport ``E / (m g d)`` (E [J], m [kg], d [m]); inf where d <= 0.
    Scalars in, float out; arrays broadcast."""
    e, m, d = (np.asarray(v, dtype=float) for v in (energy, mass, distance))
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.where(d > 0, e / (m * g * np.where(d > 0, d, 1.0)), np.inf)
    return float(out) if out.ndim == 0 else out


def fall_time(time, fell) -> float | None:
    """Time of the first sample where the boolean trace ``fell`` is True, or None if never."""
    f = np.asarray(fell).astype(bool).reshape(-1)
    k = np.flatnonzero(f)
    return float(np.asarray(time, dtype=float)[k[0]]) if k.size else None


def first_fall(time, base_z, threshold: float) -> float | None:
    """Time of the first sample with ``base_z < threshold`` (no interpolation), or None if never.
    ``base_z`` is the base height trace, e.g. ``base[:, 2]``."""
    return fall_time(time, np.asarray(base_z, dtype=float) < threshold)
