"""mjx_infant: growing crawling in a simulated infant robot (Tsujita & Masuda) with MuJoCo MJX.

The layers, in the direction data flows: `model` (the body on its floor), `control` (pattern
generator, IK, tones, reflex and one closed-loop episode), `optim` (objective, stage schedule,
annealer and the jitted developmental programs), `jobs` (run folders, checkpoints, the develop
loop, sweeps) and `analysis` (gait metrics, the paper's figures, reports, video). `experiment`
holds the root config that ties them together.

Importing the package changes nothing process-wide and imports neither jax nor mujoco: the names
below load on first use, so the `mjx-infant` command can choose the renderer (MUJOCO_GL) first.
"""
import importlib

_EXPORTS = {"Config": "experiment", "build": "experiment", "load": "experiment", "make_run": "experiment",
            "make_rollout": "control.rollout", "ConfigError": "errors", "UsageError": "errors"}

__all__ = sorted(_EXPORTS)


def __getattr__(name):
    if name in _EXPORTS:
        return getattr(importlib.import_module(f"mjx_infant.{_EXPORTS[name]}"), name)
    raise AttributeError(f"module 'mjx_infant' has no attribute {name!r}")
