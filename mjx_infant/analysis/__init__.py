"""What a researcher looks at: `gait` (gait metrics on traces), `results` (a run folder read back,
re-simulated), `figures` (the paper's figures), `report` (`mjx-infant analyze`), `sweep_summary`
and `render` (video). The names below are the notebook's API; they load on first use."""
import importlib

_EXPORTS = {"RunResults": "results", "load": "results", "resimulate": "results", "analyze": "report",
            "gait_metrics": "report", **{f: "figures" for f in ("fig_force", "fig_gains", "fig_gait_diagram",
                                                                 "fig_objective", "fig_phases", "fig_roll")}}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"mjx_infant.analysis.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module 'mjx_infant.analysis' has no attribute {name!r}")
