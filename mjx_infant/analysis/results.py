"""A run folder read back for analysis: its config, metrics and summary (`RunResults`), and
re-simulations of its trained and untrained parameters with traces.

"Trained" is the run's best parameters (`best_params.json`); "untrained" is the run's start
(`start_params` in summary.json: `anneal.initial`, the middle of every bound, or the seed's own
draw under `anneal.untrained: random`). Both are re-simulated from the run's
own config, so the figures show exactly what the optimiser's rollouts did.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from mjx_infant import experiment
from mjx_infant.control.params import Space
from mjx_infant.errors import UsageError
from mjx_infant.jobs import simulate
from mjx_infant.jobs.runfolder import RunFolder


@dataclass
class RunResults:
    folder: RunFolder
    config: experiment.Config
    metrics: list[dict]
    summary: dict
    space: Space

    @property
    def path(self) -> Path:
        return self.folder.path

    def params(self, which: str):
        if which == "best":
            return self.space.load(self.folder.best_params_file)
        if which == "initial":  # the run's own start (a seed's draw under anneal.untrained: random)
            start = self.summary.get("start_params")
            return self.space.from_json(start, str(self.folder.summary_file)) if start else \
                self.space.initial(self.config.anneal.initial)
        raise UsageError(f"--params must be 'best' or 'initial', got {which!r}")


def load(run_dir: str | Path) -> RunResults:
    folder = RunFolder(run_dir)
    for need in (folder.config_file, folder.metrics_file, folder.summary_file, folder.best_params_file):
        if not need.is_file():
            raise UsageError(f"{folder.path} is not a finished-or-checkpointed run folder: {need.name} is missing")
    cfg = experiment.load(folder.config_file)
    return RunResults(folder=folder, config=cfg, metrics=folder.metrics(), summary=folder.summary(),
                      space=experiment.space(cfg))


def resimulate(run: RunResults, which=("initial", "best"), seconds: float | None = None, seed: int = 0):
    """(infant, {name: (terms dict, traces dict of numpy arrays)}), one jitted rollout shared by all."""
    sim = simulate.simulator(run.config, seconds, traces=True)
    return sim.infant, {name: sim.one(run.params(name), seed) for name in which}
