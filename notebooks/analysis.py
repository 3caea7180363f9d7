# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Analysing a developmental run
#
# Loads a run folder written by `mjx-infant develop` through the public API, prints the training
# summary and the gait metrics of the trained and untrained robot, and shows the paper's figures.
# Set `RUN_DIR` (or the environment variable `MJX_INFANT_RUN`) to your run folder.
# Open it in Jupyter with jupytext (`jupytext --to notebook notebooks/analysis.py`) or run it as a
# script: `python notebooks/analysis.py`.

# %%
import os
from pathlib import Path

import numpy as np

from mjx_infant import analysis

RUN_DIR = Path(os.environ.get("MJX_INFANT_RUN", "runs/quick"))
run = analysis.load(RUN_DIR)
print(f"{RUN_DIR}: {run.summary['iterations_done']} / {run.summary['iterations_total']} iterations, "
      f"stages {run.summary['stages']}, best U {run.summary['best_U_mean']:.4f} ± {run.summary['best_U_std']:.4f} "
      f"(found in stage {run.summary['best_stage']})")

# %% [markdown]
# ## Training profile: best U and the population, per iteration

# %%
iterations = np.array([m["iteration"] for m in run.metrics])
best_u = np.array([m["best_U_mean"] for m in run.metrics])  # the race's champion: a mean over fresh rollouts
stage = [m["stage_name"] for m in run.metrics]
for name in dict.fromkeys(stage):
    rows = [i for i, s in enumerate(stage) if s == name]
    print(f"{name:>10}: iterations {iterations[rows[0]]}-{iterations[rows[-1]]}, best U {best_u[rows[-1]]:.4f}, "
          f"mean acceptance {np.mean([run.metrics[i]['acceptance'] for i in rows]):.2f}, "
          f"proposals fell {np.mean([run.metrics[i]['fell_mean'] for i in rows]):.2f}")

# %% [markdown]
# ## Trained against untrained: re-simulated with traces

# %%
infant, sims = analysis.resimulate(run, seconds=run.config.analysis.seconds)
metrics = {name: analysis.gait_metrics(terms, traces, infant, run.config) for name, (terms, traces) in sims.items()}
for key in metrics["best"]:
    print(f"{key:>24}  trained: {metrics['best'][key]}   untrained: {metrics['initial'][key]}")

# %% [markdown]
# ## Figures (the paper's Figs. 5-13)

# %%
figures = run.folder.figures
figures.mkdir(exist_ok=True)
analysis.fig_gains(run, "kp", figures / "gains_kp.png")
analysis.fig_phases(run, figures / "phases.png")
analysis.fig_roll(sims, figures / "roll_phase_portrait.png", run.config.analysis)
analysis.fig_gait_diagram(sims, figures / "gait_diagram.png", run.config.analysis)
analysis.fig_force(sims, figures / "leg_force.png")
try:
    from IPython.display import Image, display

    for name in ("gains_kp", "phases", "roll_phase_portrait", "gait_diagram", "leg_force"):
        display(Image(filename=str(figures / f"{name}.png")))
except ImportError:  # run as a script: the PNGs are on disk
    print("figures written to", figures)
