"""The phase landscape: its patterns are the gaits they are named after, gamma turns the way the
docs say, the mirror is the left-right swap, the line's cells command their D, the report pools
searches and ranks them at both budgets, the "follows the command" rule, and a tiny landscape (grid
and line) runs, reports and refuses to resume under other settings."""
import json
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_infant import cli, config
from mjx_infant.analysis import landscape as report
from mjx_infant.analysis import phases
from mjx_infant.experiment import AnalysisConfig
from mjx_infant.control import cpg, patterns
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
    rows = json.loads((out / "landscape_scores.json").read_text())["points"]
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
    # the default start is the middle of every bound (all phases pi): the cell counts its footfalls from its
    # left arm, so the torso stays in phase with it
    g = np.asarray(list(start["gamma"].values()))
    assert g[0] == pytest.approx(math.pi) and start["gamma_b"] == pytest.approx(math.pi)
    np.testing.assert_allclose(np.mod(g - g[0], 2 * math.pi), landscape.gamma(0.5, 0.0), atol=1e-6)
    md = (out / "landscape.md").read_text()
    assert "### progress:power ratio 3 × calibrated" in md and (out / "landscape.png").is_file()
    other = ["landscape", str(tmp_path / "base.yaml"), "--out", str(out), "--grid", "4", "--ratios", "1", "3",
             "--iterations", "2", "--set", "anneal.best_evals=3"]
    assert cli.main(other) == 2
    assert "grid 2 (asked 4)" in capsys.readouterr().err


def test_line_cells_command_their_diagonality():
    cs = landscape.line_cells(4)
    assert [c["name"] for c in cs] == ["d0", "d25", "d50", "d75", "pronk", "bound"]
    assert [c["d"] for c in cs] == [0.0, 25.0, 50.0, 75.0, None, None]
    assert [c["gait"] for c in cs] == ["pace", "lateral-sequence walk", "trot", "diagonal-sequence walk",
                                       "in phase (pronk)", "bound"]
    # LA, RA, LL, RL footfalls: the LS singlefoot lands LA, RL, RA, LL a quarter cycle apart
    assert landscape.footfalls(cs[1]["x"], cs[1]["y"]) == (0.0, 0.5, 0.75, 0.25)
    assert landscape.footfalls(cs[4]["x"], cs[4]["y"]) == (0.0, 0.0, 0.0, 0.0)
    assert landscape.footfalls(cs[5]["x"], cs[5]["y"]) == (0.0, 0.0, 0.5, 0.5)
    tol = AnalysisConfig().phase_tol
    for c, d in zip(cs, [0.0, 25.0, 50.0, 75.0, 0.0, 50.0]):
        ph = phase_matrix(landscape.footfalls(c["x"], c["y"]))
        assert landscape.commanded_d(c["x"], c["y"]) == pytest.approx(d)
        assert 100 * ph[2, 0] == pytest.approx(d)  # Hildebrand's D: the left arm after the left leg
        assert phases.gait_name(ph, tol) == NAMES[c["gait"]]
    assert [c["d"] for c in landscape.line_cells(16)][:3] == [0.0, 6.25, 12.5]
    with pytest.raises(UsageError, match="--line 3"):
        landscape.line_cells(3)
    with pytest.raises(UsageError, match="--grid 8 and --line 16"):
        landscape.layout(8, 16)
    assert landscape.layout(None, None) == {"grid": 8, "line": None, "only": []}
    assert landscape.layout(None, 16) == {"grid": None, "line": 16, "only": []}


def test_cells_keep_only_the_named_cells_of_the_line_and_refuse_others_by_name(tmp_path):
    assert [c["name"] for c in landscape.line_cells(16, ["d43.75", "pronk"])] == ["d43.75", "pronk"]
    with pytest.raises(UsageError, match="--cells d40: not cells of --line 16"):
        landscape.line_cells(16, ["d43.75", "d40"])
    with pytest.raises(UsageError, match="--cells d50 needs --line"):
        landscape.layout(8, None, ["d50"])
    (tmp_path / "base.yaml").write_text("anneal: {population: 2}\nepisode: {seconds: 0.3}\n")
    out = tmp_path / "ls"
    landscape.plan(str(tmp_path / "base.yaml"), out, landscape.layout(None, 4, ["d25", "d50"]), [1.0], 2, "")
    assert sorted(p.stem for p in (out / "starts").iterdir()) == ["d25", "d50"]
    plan = landscape.read_plan(out)
    assert [c["name"] for c in plan["cells"]] == ["d25", "d50"]
    assert "--line 4 --cells d25 d50" in landscape.command(plan, out)


def _contacts(per=(1.0, 1.0, 1.0, 1.0), cv=0.05, d=50.0, gait="trot"):
    return {"touchdowns_per_cycle": list(per), "stride_cv_max": cv, "diagonality_percent": d, "gait": gait}


@pytest.mark.parametrize("c, d_commanded, expected", [
    (_contacts(), 50.0, None),
    (_contacts(per=(1.15, 0.85, 1.0, 1.0)), 50.0, None),  # the bounds are within
    (_contacts(per=(1.0, 1.0, 1.5, 1.0)), 50.0, "irregular"),  # a leg lands 1.5 times a cycle
    (_contacts(per=(1.0, 1.0, None, 1.0)), 50.0, "irregular"),  # a limb without strides
    (_contacts(cv=0.1), 50.0, "irregular"),  # CV must be below 0.1
    (_contacts(cv=None), 50.0, "irregular"),
    (_contacts(d=None), 25.0, "irregular"),
    (_contacts(d=56.25), 50.0, None),  # 1/16 cycle off
    (_contacts(d=57.0), 50.0, "other D"),
    (_contacts(d=97.0), 0.0, None),  # D wraps: 97 % is 3 % from 0
    (_contacts(d=32.0), 25.0, "other D"),  # regular diagonal couplets where the singlefoot was commanded
    (_contacts(gait="fell"), 50.0, "fell"),
])
def test_departure_from_the_command(c, d_commanded, expected):
    assert report.departure(c, d_commanded) == expected


def _row(cell, search, score, half, ratio="r1", departure=None, d=None):
    x, y = patterns.lags(cell)
    return {"cell": cell, "search": search, "ratio": ratio, "score": score, "score_half": half, "x": x,
            "named": None, "d_commanded": landscape.commanded_d(x, y), "departure": departure,
            "diagonality_percent": d, "hildebrand": departure or "trot"}


def test_summarise_pools_searches_and_ranks_both_budgets():
    table = {  # cell: (full-budget scores, half-budget scores) of three searches
        "d0": ([-3.0, -3.0, -3.0], [-2.0, -2.0, -2.0]),
        "d25": ([-5.0, -5.2, -4.8], [-4.0, -4.2, -4.4]),
        "d50": ([-4.9, -4.8, -5.0], [-4.5, -4.6, -4.4]),
        "pronk": ([-4.0, -4.2, -3.8], [-4.3, -4.3, -4.3]),
    }
    gone = {("d25", 1): "irregular", ("d25", 2): "other D"}  # how d25's searches depart from the command
    rows = [_row(cell, f"s{k}", full[k], half[k], departure=gone.get((cell, k)), d=20.0 + k)
            for cell, (full, half) in table.items() for k in range(3)]
    # a second ratio without half-budget scores, where the pronk wins and the trot is beyond the peak's SD
    rows += [_row(c, f"s{k}", v[k], None, ratio="r2") for c, v in
             {"d25": [-5.0, -5.2, -4.8], "d50": [-4.0, -4.1, -3.9], "pronk": [-6.0, -6.0, -6.0]}.items() for k in range(3)]
    s = report.summarise(rows)
    r1 = s["r1"]
    cells = {c["cell"]: c for c in r1["cells"]}
    assert cells["d25"]["mean"] == pytest.approx(-5.0) and cells["d25"]["sd"] == pytest.approx(0.2)
    assert cells["d50"]["mean"] == pytest.approx(-4.9) and cells["d50"]["sd"] == pytest.approx(0.1)
    assert cells["d0"]["sd"] == 0.0 and cells["pronk"]["mean_half"] == pytest.approx(-4.3)
    assert cells["d25"]["follows"] == pytest.approx(1 / 3) and cells["d25"]["contacts_d"] == [20.0, 21.0, 22.0]
    assert cells["d25"]["departures"] == [None, "irregular", "other D"] and cells["d50"]["follows"] == 1.0
    assert r1["ranking"] == ["d25", "d50", "pronk", "d0"]
    assert r1["ranking_half"] == ["d50", "pronk", "d25", "d0"] and r1["top_same"] is False
    peak = r1["peak"]
    assert (peak["cell"], peak["d_commanded"], peak["contacts_d"]) == ("d25", 25.0, [20.0, 21.0, 22.0])
    assert peak["trot_gap"] == pytest.approx(0.1) and peak["trot_within_sd"] is True
    md = "\n".join(report._summary_section(r1, "r1", 20))
    assert "peak at D = 25 %" in md and "within the peak's between-search SD" in md
    assert "**1 of the peak cell's 3 searches step irregularly**" in md
    assert "1 of its 3 searches step regularly, but more than 1/16 cycle from the commanded D" in md
    assert "1 of the peak cell's 3 searches follow the command." in md
    assert "not in the same order" in md
    r2 = s["r2"]
    assert r2["winner"] == "pronk" and r2["peak"]["cell"] == "d25"
    assert r2["ranking_half"] is None and r2["top_same"] is None
    assert r2["peak"]["trot_gap"] == pytest.approx(1.0) and r2["peak"]["trot_within_sd"] is False
    md = "\n".join(report._summary_section(r2, "r2", 20))
    assert "off the symmetrical line" in md and "beyond the peak's between-search SD" in md
    # one search: no SD, so no verdict
    one = report.summarise([_row("d25", "s0", -5.0, -4.0), _row("d50", "s0", -4.0, -3.0)])["r1"]
    assert one["cells"][0]["sd"] is None and one["peak"]["trot_within_sd"] is None


def test_tiny_line_landscape_searches_in_one_program(tmp_path):
    (tmp_path / "base.yaml").write_text("anneal: {population: 2, best_evals: 2, seed: 5}\nepisode: {seconds: 0.3}\n"
                                        "analysis: {seconds: 2.0, transient: 0.5}\n")
    out = tmp_path / "line"
    args = ["landscape", str(tmp_path / "base.yaml"), "--out", str(out), "--line", "2", "--searches", "2",
            "--ratios", "1", "--iterations", "2", "--keys", "2", "--seconds", "1"]
    with pytest.raises(UsageError, match="--searches 2 needs --line"):
        landscape.plan(str(tmp_path / "base.yaml"), tmp_path / "grid", landscape.layout(2, None), [1.0], 2, "",
                       searches=2)
    assert cli.main(args) == 0
    index = json.loads((out / "sweep" / "sweep.json").read_text())["points"]
    assert sorted((p["labels"]["cell"], p["labels"]["search"]) for p in index) == sorted(
        (c, s) for c in ("d0", "d50", "pronk", "bound") for s in ("s0", "s1"))
    assert {p["group"] for p in index} == {0}  # one program
    sweep = SweepFolder(out / "sweep")
    seeds = {}
    for e in index:
        seeds.setdefault(e["labels"]["cell"], []).append(sweep.run_folder(e).load_config().anneal.seed)
    assert all(sorted(v) == [5, 6] for v in seeds.values())
    scores = json.loads((out / "landscape_scores.json").read_text())
    assert len(scores["points"]) == 8
    for r in scores["points"]:
        assert math.isfinite(r["score"]) and math.isfinite(r["score_half"])
        # the watched rollout's speed: its forward displacement over its length, none for a fall
        assert (r["speed"] is None) == (r["gait"] == "fell")
        assert r["speed"] is None or abs(r["speed"]) < 1.0
    d50 = next(c for c in scores["summary"]["r1"]["cells"] if c["cell"] == "d50")
    pts = [r["score"] for r in scores["points"] if r["cell"] == "d50"]
    assert d50["mean"] == pytest.approx(np.mean(pts)) and d50["sd"] == pytest.approx(np.std(pts, ddof=1))
    assert d50["d_commanded"] == 50.0 and d50["named"] == "trot"
    md = (out / "landscape.md").read_text()
    assert "--line 2 --searches 2" in md and "At half budget" in md
    assert "8 rollouts of 0.3 s per iteration: 16 per search" in md  # paired: 2P + 2K
    assert (out / "landscape.png").is_file() and (out / "landscape_hildebrand.png").is_file()


def test_start_set_changes_the_start_scalars_in_every_cell_and_is_refused_by_name(tmp_path):
    (tmp_path / "base.yaml").write_text("anneal: {population: 2}\nepisode: {seconds: 0.3}\n")
    out, base = tmp_path / "ls", str(tmp_path / "base.yaml")
    landscape.plan(base, out, landscape.layout(None, 2), [1.0], 2, "", start_set={"twist": 0.0, "gamma_b": 1.5})
    for name in ("d0", "d50", "pronk", "bound"):
        start = json.loads((out / "starts" / f"{name}.json").read_text())
        assert start["twist"] == 0.0 and start["gamma_b"] == pytest.approx(1.5)
    plan = landscape.read_plan(out)
    assert plan["start_set"] == {"twist": 0.0, "gamma_b": 1.5}
    assert "--start-set twist=0 --start-set gamma_b=1.5" in landscape.command(plan, out)
    with pytest.raises(UsageError, match=r"--start-set kp: not one of the start's scalars"):
        landscape.plan(base, tmp_path / "x", landscape.layout(None, 2), [1.0], 2, "", start_set={"kp": 1.0})
    with pytest.raises(config.ConfigError, match="twist"):  # beyond the twist's bounds
        landscape.plan(base, tmp_path / "y", landscape.layout(None, 2), [1.0], 2, "", start_set={"twist": 99.0})
    assert cli.main(["landscape", base, "--out", str(tmp_path / "z"), "--line", "2", "--start-set", "twist"]) == 2
