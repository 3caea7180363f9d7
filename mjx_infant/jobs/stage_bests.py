"""What each developmental stage did, read from a run's metrics rows: the best at the stage's end
(the race's champion, a mean over fresh rollouts), whether the stage crowned it (so it beat the
best the stage started with, under the stage's own weights), how far each parameter group had
moved from the start, and the search's state as the stage ended: temperature, each group's step
size, acceptance and the share of proposals that fell. `summary.json` and `report.md` hold it."""
from __future__ import annotations

# the search's state at a stage's end: the mean over its last fifth (at least one iteration)
_END = ("temperature", "acceptance", "fell_mean", "sigma_gains", "sigma_phases", "sigma_twist")


def summarize(rows: list[dict]) -> list[dict]:
    """One entry per stage reached, in the order run; a stage still running ends at its last row."""
    out: list[dict] = []
    for row in rows:
        if out and out[-1]["index"] == row["stage"]:
            out[-1]["rows"].append(row)
        else:
            out.append({"index": row["stage"], "rows": [row]})
    stages = []
    for st in out:
        rows_, last = st["rows"], st["rows"][-1]
        tail = rows_[-max(1, len(rows_) // 5):]
        entry = {"stage": last["stage_name"], "iterations": [rows_[0]["iteration"], last["iteration"]],
                 "best_U_mean": last["best_U_mean"], "best_U_std": last["best_U_std"],
                 "best_count": last["best_count"], "best_found_in": last["best_stage_name"],
                 "beat_previous": last["best_stage"] == st["index"] and last["best_crowned"] >= rows_[0]["iteration"],
                 "moved": {g: last[f"moved_{g}"] for g in ("gains", "phases", "twist")},
                 "best_params": last["best_params"]}
        for k in _END:
            vals = [r[k] for r in tail if k in r]
            if vals:
                entry[f"end_{k}"] = sum(vals) / len(vals)
        stages.append(entry)
    return stages
