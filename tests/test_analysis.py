"""analyze, render and the notebook on a tiny run folder."""
import json
import os
import runpy
from pathlib import Path

import imageio.v3 as iio
import numpy as np
import pytest
from PIL import Image

from mjx_infant import cli
from mjx_infant.model.body import LIMBS

ROOT = Path(__file__).parents[1]
TINY = ["anneal.population=2", "anneal.islands=[start, trot]", "episode.seconds=1.0", "run.chunk=1", "run.checkpoint_every=1", "schedule.ramp=1",
        "analysis.seconds=1.0", "analysis.transient=0.2"] + [
    f"schedule.stages.{s}.iterations=1" for s in ("tones", "primitive", "efficient", "bipedal")]


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory):
    run = tmp_path_factory.mktemp("analysis") / "run"
    sets = [a for s in TINY + [f"run.compile_cache={tmp_path_factory.mktemp('cache')}"] for a in ("--set", s)]
    assert cli.main(["develop", str(ROOT / "configs/quick.yaml"), "--run-dir", str(run), *sets]) == 0
    return run


def test_analyze_writes_figures_and_report(run_dir):
    assert cli.main(["analyze", str(run_dir)]) == 0
    report = (run_dir / "report.md").read_text()
    names = ["gains_kp", "gains_kd", "phases", "objective", "roll_phase_portrait", "leg_force", "gait_diagram",
             "hildebrand", "snapshots_trained", "snapshots_untrained"]
    for name in names:
        path = run_dir / "figures" / f"{name}.png"
        img = np.asarray(Image.open(path).convert("L"))
        assert img.shape[0] > 100 and img.shape[1] > 200, name
        assert img.std() > 5, f"{name} is blank"  # something was drawn
        assert f"figures/{name}.png" in report
    metrics = json.loads((run_dir / "gait_metrics.json").read_text())
    assert set(metrics) == {"best", "initial"}
    assert {"duty_factor", "diagonality_percent", "gait", "speed_m_per_s", "cost_of_transport",
            "roll_return_multiplier", "fell", "knee_air_per_swing", "knee_flights_per_cycle"} <= set(metrics["best"])
    assert set(metrics["best"]["phase"]) == set(metrics["best"]["phase"]["left_arm"]) == set(LIMBS)
    for knee in ("left_leg", "right_leg"):  # a number, or null with its reason
        air = metrics["best"]["knee_air_per_swing"][knee]
        assert air["mean"] is not None or metrics["best"]["reasons"]["knee_air_per_swing"][knee]
    assert "untrained" in report and "trained" in report and "### Knee steps" in report


# Every re-simulation here is 1 s long, the run's episode, so all share one compiled rollout.
@pytest.mark.parametrize("suffix, fps, seconds", [(".mp4", 20, 1.0), (".gif", 8, 1.0)])
def test_render_writes_a_video_of_the_stated_length(run_dir, tmp_path, suffix, fps, seconds):
    out = tmp_path / f"crawl{suffix}"
    assert cli.main(["render", str(run_dir), "--seconds", str(seconds), "--fps", str(fps), "--out", str(out),
                     "--height", "120", "--width", "160"]) == 0
    frames = iio.imread(out)
    assert frames.shape[1:3] == (120, 160)
    assert abs(len(frames) / fps - seconds) <= 1.5 / fps  # the clip lasts the requested time
    assert frames.std() > 5
    assert cli.main(["render", str(run_dir), "--out", str(out)]) == 2  # no silent overwrite


def test_notebook_runs_on_the_run_folder(run_dir, monkeypatch):
    monkeypatch.setenv("MJX_INFANT_RUN", str(run_dir))
    ns = runpy.run_path(str(ROOT / "notebooks" / "analysis.py"))
    assert set(ns["metrics"]) == {"best", "initial"}
    assert (run_dir / "figures" / "gait_diagram.png").stat().st_size > 0
    assert os.environ["MUJOCO_GL"]


def test_without_libegl_the_package_imports_and_render_says_what_is_missing(tmp_path):
    """The GPU image has no libEGL: under MUJOCO_GL=egl mujoco's import itself fails there."""
    import subprocess
    import sys

    code = ("import ctypes.util; ctypes.util.find_library = lambda name: None\n"
            "import os, mjx_infant; from mjx_infant import cli\n"
            f"code = cli.main(['render', {str(tmp_path)!r}, '--out', {str(tmp_path / 'v.mp4')!r}])\n"
            "print(os.environ['MUJOCO_GL'])\n"  # the command, not the import, chooses it
            "raise SystemExit(code)\n")
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert out.stdout.split() == ["disable"]
    assert out.returncode == 2 and "MUJOCO_GL=disable" in out.stderr and "libEGL" in out.stderr
