"""Every gait metric of one rollout at once (`summarize`), composed from `contacts`, `phases`,
`hildebrand`, `roll`, `motion` and, given the body, `steps`. Its keys are the metrics' names in
gait_metrics.json and report.md; docs/analysis.md defines each."""
from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from mjx_infant.analysis import contacts, hildebrand, motion, phases, roll, steps
from mjx_infant.experiment import AnalysisConfig


def _get(traces: Any, key: str) -> np.ndarray:
    if isinstance(traces, Mapping) or hasattr(traces, "files"):  # dict or np.load(...) of .npz
        return np.asarray(traces[key])
    return np.asarray(getattr(traces, key))


def summarize(traces: Any, cfg: AnalysisConfig = AnalysisConfig(), *, fell: bool = False,
              knees: steps.Knees | None = None) -> dict:
    """The gait metrics of one rollout's traces (the rollout's ``Traces``, a dict, or
    ``np.load('traces.npz')``) under the analysis settings ``cfg``, and under ``reasons``, with the
    same key, why each NaN is NaN and why a verdict ('irregular', 'no cycle') is what it is.

    Keys: `contacts.measures`' (window_s, strides, duty_factor, stride_period_s,
    stride_period_cv), `phases.measures`' (phase, phase_coherence, diagonality_percent, gait,
    diagonal_in_phase), `hildebrand.measures`' (hildebrand, fore_duty_percent, hind_duty_percent),
    `motion.measures`' (speed_m_per_s), `roll.limit_cycle`'s (section_points,
    roll_amplitude_rad, roll_return_spread, roll_return_multiplier, limit_cycle) and, with
    ``knees``, `steps.measures`'. ``fell``: the robot fell (then 'no cycle').
    """
    time, base = np.asarray(_get(traces, "time"), dtype=float).reshape(-1), _get(traces, "base")
    t, c = contacts.clean_contact(time, _get(traces, "tip_contact"), cfg.min_stance, cfg.min_swing, cfg.transient)
    limbs, limbs_why = contacts.measures(t, c)
    phase, phase_why = phases.measures(t, c, cfg.phase_tol, list(limbs["strides"].values()),
                                       list(limbs["stride_period_cv"].values()))
    names, names_why = hildebrand.measures(phase["gait"], phase["diagonality_percent"], limbs["duty_factor"],
                                           phase_why["gait"])
    move, move_why = motion.measures(time, base, cfg.transient)
    cycle, cycle_why = roll.limit_cycle(time, _get(traces, "roll"), _get(traces, "roll_rate"),
                                        _get(traces, "phase_pace"), base, section_phase=cfg.section_phase,
                                        transient=cfg.transient, fell=fell)
    out = {**limbs, **phase, **names, **move, **cycle}
    reasons = {**limbs_why, **phase_why, **names_why, **move_why, **cycle_why}
    if knees is not None:
        knee, knee_why = steps.measures(knees, {k: _get(traces, k) for k in ("time", "qpos", "tip_contact",
                                                                            "stance", "base")}, cfg.transient)
        out.update(knee)
        reasons.update(knee_why)
    return {**out, "reasons": reasons}
