"""What a researcher looks at. On one rollout's traces: `contacts`, `phases`, `roll`, `motion` and
`steps` (knee steps), composed by `gait.summarize`. A run: `results` (its folder read back,
re-simulated), `figures` (the paper's figures), `report` (`mjx-infant analyze`), `render` (video).
A sweep: `sweep_summary`; a study: `evaluation`, `statistics`, `study` (`mjx-infant study`); the
phase landscape: `landscape`. The names below are the notebook's API; they load on first use."""
import importlib

_EXPORTS = {"RunResults": "results", "load": "results", "resimulate": "results", "analyze": "report",
            "gait_metrics": "report", **{f: "figures" for f in ("fig_force", "fig_gains", "fig_gait_diagram",
                                                                 "fig_hildebrand", "fig_objective", "fig_phases",
                                                                 "fig_roll")}}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"mjx_infant.analysis.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module 'mjx_infant.analysis' has no attribute {name!r}")
