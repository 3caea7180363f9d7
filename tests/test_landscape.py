"""The phase landscape: its patterns are the gaits they are named after, gamma turns the way the
docs say, the mirror is the left-right swap, and a tiny landscape runs, reports and refuses to
resume under other settings."""
import json
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_infant import cli, config
from mjx_infant.analysis import phases
from mjx_infant.experiment import AnalysisConfig
from mjx_infant.control import cpg
from mjx_infant.errors import UsageError
from mjx_infant.jobs import landscape
from mjx_infant.jobs.runfolder import SweepFolder


def phase_matrix(f):
    """(4, 4) lag of limb j's touch-down after limb i's, from footfall phases f [cycles]."""
    f = np.asarray(f)
    return np.mod(f[None, :] - f[:, None], 1.0)


NAMES = {"in phase (pronk)": "bound/gallop", "bound": "bound/gallop", "pace": "pace", "trot": "trot",
         "lateral-sequence walk": "lateral-sequence walk", "diagonal-sequence walk": "diagonal-sequence walk"}


@pytest.mark.parametrize("name", list(landscape.GAITS))
def test_each_named_pattern_is_the_gait_the_analysis_names(name):
    x, y = landscape.GAITS[name]
    ph = phase_matrix(landscape.footfalls(x, y))
    tol = AnalysisConfig().phase_tol
    assert phases.gait_name(ph, tol) == NAMES[name]
    assert phases.diagonal_in_phase(ph, tol) == (name == "trot")
    cell = next(c for c in landscape.cells(8) if c["gait"] == name)
    assert (cell["x"], cell["y"]) == (x, y)


def test_gamma_turns_as_documented():
    """phi_i = phi_pace + gamma_i: limb i touches down (phi_i wraps through 0) when the pacemaker
    reaches the footfall phase f_i, so gamma_i = -2 pi f_i."""
    f = landscape.footfalls(*landscape.GAITS["lateral-sequence walk"])  # four distinct footfalls
    g = jnp.asarray(landscape.gamma(*landscape.GAITS["lateral-sequence walk"]))
    dt, omega = 0.001, 2 * np.pi
    state = cpg.init(g, 0.0, 0.75)

    def body(s, _):
        s2 = cpg.step(s, dt, omega, g, 0.0, 1000.0, jnp.zeros(4, bool), 0.75)
        return s2, (s2.pace, s2.limb < s.limb)  # a wrap: 2 pi -> 0

    _, (pace, wrapped) = jax.lax.scan(body, state, None, length=1000)
    pace, wrapped = np.asarray(pace), np.asarray(wrapped)
    for i in range(4):
        at = pace[np.flatnonzero(wrapped[:, i])[0]] / (2 * np.pi)
        assert min(abs(at - f[i]), 1 - abs(at - f[i])) < 0.01


def test_mirror_is_the_left_right_swap():
    grid = 8
    for c in landscape.cells(grid):
        la, ra, ll, rl = landscape.footfalls(c["x"], c["y"])
        swapped = np.mod(np.array([ra, la, rl, ll]) - ra, 1.0)  # new left arm = old right arm
        mirrored = landscape.footfalls((grid - c["i"]) / grid, c["y"])
        np.testing.assert_allclose(swapped, mirrored, atol=1e-12)
        assert landscape.mirror(grid - c["i"], grid) == c["i"] or c["i"] in (0, grid // 2)
    assert len(landscape.cells(grid)) == (grid // 2 + 1) * grid
    with pytest.raises(UsageError, match="--grid 3"):
        landscape.cells(3)


def test_tiny_landscape_runs_reports_and_refuses_other_settings(tmp_path, capsys):
    (tmp_path / "base.yaml").write_text("anneal: {population: 2, best_evals: 2}\nepisode: {seconds: 0.3}\n"
                                        "analysis: {seconds: 2.0, transient: 0.5}\n")
    out = tmp_path / "ls"
    args = ["landscape", str(tmp_path / "base.yaml"), "--out", str(out), "--grid", "2", "--ratios", "1", "3",
            "--iterations", "2", "--keys", "2", "--seconds", "1", "--set", "anneal.best_evals=3"]
    assert cli.main(args) == 0
    rows = json.loads((out / "landscape_scores.json").read_text())
    assert sorted((r["cell"], r["ratio"]) for r in rows) == sorted(
        (f"ra{i}-rl{j}", r) for i in (0, 1) for j in (0, 1) for r in ("r1", "r3"))
    for r in rows:
        assert math.isfinite(r["score"]) and 0.0 <= r["fell_rate"] <= 1.0
        assert r["commanded"] == list(landscape.footfalls(r["i"] / 2, r["j"] / 2)[1:])
    # the ratio divides the progress scale, and only that differs between the two ratios' configs
    sweep = SweepFolder(out / "sweep")
    cfgs = {tuple(e["labels"].values()): config.to_dict(sweep.run_folder(e).load_config())
            for e in sweep.index()["points"]}
    a, b = cfgs[("ra1-rl0", "r1")], cfgs[("ra1-rl0", "r3")]
    assert b["objective"].pop("progress_ref") == pytest.approx(a["objective"].pop("progress_ref") / 3)
    assert a == b and a["anneal"]["best_evals"] == 3
    assert a["schedule"]["order"] == ["efficient"] and "gamma" not in a["schedule"]["stages"]["efficient"]["groups"]
    plan = json.loads((out / "landscape.json").read_text())
    cells = {c["name"]: c for c in plan["cells"]}
    assert cells["ra1-rl0"]["gait"] == "trot" and cells["ra0-rl1"]["gait"] == "bound"
    start = json.loads((out / "starts" / "ra1-rl0.json").read_text())
    np.testing.assert_allclose(list(start["gamma"].values()), landscape.gamma(0.5, 0.0), atol=1e-6)
    md = (out / "landscape.md").read_text()
    assert "### progress:power ratio 3 × calibrated" in md and (out / "landscape.png").is_file()
    other = ["landscape", str(tmp_path / "base.yaml"), "--out", str(out), "--grid", "4", "--ratios", "1", "3",
             "--iterations", "2", "--set", "anneal.best_evals=3"]
    assert cli.main(other) == 2
    assert "grid 2 (asked 4)" in capsys.readouterr().err
