"""A study: the common final evaluation of a sweep whose points are arms x seeds.

Every point's final best parameters (`best_params.json`) and every chain's best
(`chains_best.npz`) are re-simulated from the same start, for the same `seconds`, and measured
on the same criteria, whatever objective each arm was trained under:

- crawls: forward at least `CRAWL_DISTANCE` in the first `CRAWL_SECONDS` without falling;
- the gait (`gait.summarize`, after the analysis transient): name, Hildebrand's D, the largest
  stride-period CV over the limbs, the roll limit-cycle verdict, the speed after the transient;
- cost of transport: the actuators' work over the episode / (body weight x forward distance).

Per arm: the success rate of the seeds' final bests with its 95 % Wilson interval, the same over
every chain, the speeds, and a two-sided Mann-Whitney U test of the seeds' speeds against the
reference arm's. Learning curves use one fixed common score for every arm and iteration: U of
the run's best point (its stored terms) under the weights of the reference arm's last stage.
Each stage's weighted terms (alpha tracking, beta progress, w power, the eye term and the
penalties, over the population's mean terms) show what the weights do in effect.

The common score of a parameter set is the same U on fresh rollouts: its mean and SD over
`SCORE_KEYS` initial-state draws of the training episode's length. It is computed for every
seed's final best and for parameter sets given with `compare` (e.g. the hand-set crawl,
measured under the reference arm's config), which says whether a gait the search did not find
scores better than what it found (a search failure) or worse (the objective prefers another gait).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from mjx_infant import config, experiment
from mjx_infant.analysis import figures, gait
from mjx_infant.control.rollout import Terms
from mjx_infant.errors import UsageError
from mjx_infant.optim import objective
from mjx_infant.jobs.runfolder import SweepFolder, is_sweep

CRAWL_DISTANCE = 0.2  # [m]
CRAWL_SECONDS = 5.0  # [s]
ARM_KEY = "arm"  # the sweep's named axis of conditions
SEED_KEY = "anneal.seed"
SCORE_KEYS = 8  # rollouts per common score


def wilson(successes: int, n: int, z: float = 1.959964) -> tuple[float, float]:
    """95 % Wilson score interval of a binomial proportion (NaN, NaN for n = 0)."""
    if n == 0:
        return math.nan, math.nan
    p = successes / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def paired_test(a, b) -> float:
    """Two-sided Wilcoxon signed-rank p-value of paired samples (NaN when fewer than 2 pairs or all
    differences are 0)."""
    from scipy import stats

    d = np.asarray(a, float) - np.asarray(b, float)
    if len(d) < 2 or not np.any(d):
        return math.nan
    return float(stats.wilcoxon(d).pvalue)


def rank_test(a, b) -> float:
    """Two-sided Mann-Whitney U p-value of two samples (NaN when either is empty or all tie)."""
    from scipy import stats

    a, b = np.asarray(a, float), np.asarray(b, float)
    if not len(a) or not len(b) or np.ptp(np.concatenate([a, b])) == 0:
        return math.nan
    return float(stats.mannwhitneyu(a, b, alternative="two-sided").pvalue)


def measure(terms: dict, traces: dict, cfg: experiment.Config, mass: float) -> dict:
    """The common criteria for one re-simulated parameter set (terms and traces as numpy)."""
    t, x = traces["time"], traces["base"][:, 0]
    k = min(int(np.searchsorted(t, CRAWL_SECONDS - 1e-9)), len(t) - 1)
    fell = bool(terms["fell"]) or bool(terms["nonfinite"])
    fall_time = min(float(terms["fall_time"]), float(terms["nonfinite_time"])) if fell else math.inf
    forward_5 = float(x[k] - x[0])
    a = cfg.analysis
    s = gait.summarize(traces, transient=a.transient, min_stance=a.min_stance, min_swing=a.min_swing,
                       tol=a.phase_tol, section_phase=a.section_phase, fell=fell)
    forward = float(terms["forward"])
    cv = [v for v in s["stride_period_cv"].values() if np.isfinite(v)]
    return {
        "crawls": bool(forward_5 >= CRAWL_DISTANCE and fall_time > CRAWL_SECONDS),
        "forward_5s": forward_5, "forward": forward, "fell": fell,
        "fall_time": fall_time if fell else None,
        "gait": s["gait"], "diagonality": finite_or_none(s["diagonality"]), "diagonal_in_phase": s["diagonal_in_phase"],
        "stride_cv_max": max(cv) if len(cv) == 4 else None, "limit_cycle": s["limit_cycle"],
        "speed": finite_or_none(s["speed"]),
        "cost_of_transport": float(terms["power"]) / (mass * 9.81 * forward) if forward > 0 else None,
    }


def finite_or_none(v):
    return float(v) if np.isfinite(v) else None


@dataclass
class Point:
    name: str
    arm: str
    seed: str
    run_dir: Path


def points(folder: SweepFolder) -> list[Point]:
    if not is_sweep(folder.path):
        raise UsageError(f"{folder.path} is not a sweep folder (no sweep.json): `mjx-infant study` reads the "
                         "folder that `mjx-infant sweep` wrote")
    out = []
    for p in folder.index()["points"]:
        labels = p["labels"]
        if ARM_KEY not in labels:
            raise UsageError(f"{folder.path} is not a study: its sweep has no axis named {ARM_KEY!r} "
                             f"(its axes: {sorted(labels)})")
        out.append(Point(p["name"], labels[ARM_KEY], labels.get(SEED_KEY, "0"), folder.run_folder(p).path))
    return out


def simulator(cfg: experiment.Config, seconds: float, cache: dict, traces: bool):
    """(infant, space, jitted rollout of stacked params over keys, body mass) for `cfg` made
    `seconds` long; one compile per static signature."""
    import jax

    from mjx_infant.control import rollout

    cfg = config.replace(cfg, episode=config.replace(cfg.episode, seconds=seconds))
    signature = (experiment.static_signature(cfg), traces)
    if signature not in cache:
        inf, space = experiment.build(cfg), experiment.space(cfg)
        fn = jax.jit(jax.vmap(rollout.make_rollout(inf, space, cfg.episode, traces=traces), in_axes=(0, 0, None)))
        cache[signature] = (inf, space, fn, float(inf.model.body_subtreemass[1]))
    return cfg, cache[signature]


def _reference_config(folder: SweepFolder, reference: str) -> experiment.Config:
    from mjx_infant.jobs.runfolder import RunFolder

    pts = points(folder)
    arms = list(dict.fromkeys(p.arm for p in pts))
    if reference not in arms:
        raise UsageError(f"the reference arm {reference!r} is not among the study's arms {arms}")
    return RunFolder(next(p.run_dir for p in pts if p.arm == reference)).load_config()


def _given_files(compare) -> list[Path]:
    missing = [str(c) for c in compare if not Path(c).is_file()]
    if missing:
        raise UsageError(f"--compare {missing[0]}: no such parameter file")
    return [Path(c) for c in compare]


def _jobs(folder: SweepFolder, compare, reference: str) -> list[tuple]:
    """(row labels, config, source) of every point (source: its RunFolder) and of each params JSON
    in `compare` (source: its Path; config: the `reference` arm's)."""
    from mjx_infant.jobs.runfolder import RunFolder

    jobs = []
    for pt in points(folder):
        run = RunFolder(pt.run_dir)
        if not run.best_params_file.is_file():
            raise UsageError(f"{run.path} has no {run.best_params_file.name}: run or resume the sweep first")
        jobs.append(({"point": pt.name, "arm": pt.arm, "seed": pt.seed}, run.load_config(), run))
    if compare:
        ref_cfg = _reference_config(folder, reference)
        jobs += [({"point": None, "arm": c.name, "seed": None}, ref_cfg, c) for c in _given_files(compare)]
    return jobs


def evaluate(sweep_dir: str | Path, seconds: float = 10.0, chains: bool = True, seed: int = 0,
             compare=(), reference: str = "paper") -> list[dict]:
    """One row per re-simulated parameter set: the point, `which` ('best', 'chain' or 'given'),
    the chain index, and `measure`'s criteria. Every point is re-simulated with its own config,
    `seconds` long, from the rollout key `seed`; each params JSON in `compare` (row arm: its file
    name) with the `reference` arm's config."""
    import jax

    rows, cache = [], {}
    for labels, cfg, source in _jobs(SweepFolder(sweep_dir), compare, reference):
        cfg, (inf, space, fn, mass) = simulator(cfg, seconds, cache, traces=True)
        if isinstance(source, Path):
            params, which = [space.load(source)], [("given", None)]
        else:
            params, which = [space.load(source.best_params_file)], [("best", None)]
            if chains and source.chains_best_file.is_file():
                xs, _ = source.chains_best()
                params += [space.from_unit(jax.numpy.asarray(x)) for x in xs]
                which += [("chain", i) for i in range(len(xs))]
        stacked = jax.tree.map(lambda *a: jax.numpy.stack(a), *params)
        keys = jax.numpy.stack([jax.random.key(seed)] * len(params))
        res = fn(stacked, keys, experiment.controller(cfg))
        terms = {k: np.asarray(v) for k, v in res.terms._asdict().items()}
        traces = {k: np.asarray(v) for k, v in res.traces._asdict().items()}
        for j, (kind, chain) in enumerate(which):
            one = measure({k: v[j] for k, v in terms.items()}, {k: v[j] for k, v in traces.items()}, cfg, mass)
            rows.append({**labels, "which": kind, "chain": chain, **one})
    return rows


def score(cfg: experiment.Config, params, final: objective.Weights, scales: objective.Scales,
          keys: int = SCORE_KEYS, seed: int = 1, cache: dict | None = None) -> dict:
    """The common score of one parameter set (a `Params`) under `cfg`: U under the weights `final`
    and `scales`, over `keys` rollouts (keys split from `seed`) of `cfg`'s training length; its
    mean, SD and the fraction of rollouts that fell. `cache` keeps compiled rollouts between calls."""
    import jax

    cfg, (_, _, fn, _) = simulator(cfg, cfg.episode.seconds, {} if cache is None else cache, traces=False)
    ks = jax.random.split(jax.random.key(seed), keys)
    res = fn(jax.tree.map(lambda a: jax.numpy.stack([a] * keys), params), ks, experiment.controller(cfg))
    u = np.asarray(jax.vmap(lambda t: objective.cost(t, final, scales))(res.terms), np.float64)
    return {"score": float(np.mean(u)), "score_sd": float(np.std(u)),
            "fell_rate": float(np.mean(np.asarray(res.terms.fell) | np.asarray(res.terms.nonfinite)))}


def scores(sweep_dir: str | Path, compare=(), reference: str = "paper", keys: int = SCORE_KEYS,
           seed: int = 1) -> list[dict]:
    """`score` of every point's final best and of each params JSON in `compare`, under the
    `reference` arm's last-stage weights and scales; points with their own config, the given sets
    with the reference arm's."""
    folder = SweepFolder(sweep_dir)
    ref_cfg = _reference_config(folder, reference)
    final, scales = final_weights(ref_cfg), objective.scales(ref_cfg.objective)
    rows, cache = [], {}
    for labels, cfg, source in _jobs(folder, compare, reference):
        given = isinstance(source, Path)
        params = experiment.space(cfg).load(source if given else source.best_params_file)
        labels = {**labels, "which": "given" if given else "best"}
        rows.append({**labels, **score(cfg, params, final, scales, keys, seed, cache)})
    return rows


def arm_table(rows: list[dict], reference: str, score_rows=()) -> list[dict]:
    """Per arm: success rates with Wilson intervals, speeds and the rank test against `reference`;
    with `score_rows`, the seeds' common scores and a signed-rank test against `reference`'s,
    paired by seed (the same seed is the same start, search random numbers and rollout noise)."""
    arms = list(dict.fromkeys(r["arm"] for r in rows if r["which"] != "given"))
    by_seed = {(r["arm"], r["seed"]): r["score"] for r in score_rows if r["which"] == "best"}

    def paired(arm):
        seeds = [sd for (a, sd) in by_seed if a == arm and (reference, sd) in by_seed]
        return [by_seed[(arm, sd)] for sd in seeds], [by_seed[(reference, sd)] for sd in seeds]

    def speeds(arm):
        return [r["speed"] if r["speed"] is not None else 0.0 for r in rows if r["arm"] == arm and r["which"] == "best"]

    out = []
    for arm in arms:
        best = [r for r in rows if r["arm"] == arm and r["which"] == "best"]
        chain = [r for r in rows if r["arm"] == arm and r["which"] == "chain"]
        k, n = sum(r["crawls"] for r in best), len(best)
        kc, nc = sum(r["crawls"] for r in chain), len(chain)
        sp = np.asarray(speeds(arm))
        own, ref = paired(arm)
        out.append({
            "arm": arm, "seeds": n, "crawl": k, "crawl_rate": k / n if n else math.nan, "crawl_ci": wilson(k, n),
            "chains": nc, "chain_crawl": kc, "chain_crawl_rate": kc / nc if nc else math.nan,
            "chain_crawl_ci": wilson(kc, nc),
            "speed_median": float(np.median(sp)) if n else math.nan,
            "speed_iqr": (float(np.percentile(sp, 25)), float(np.percentile(sp, 75))) if n else (math.nan, math.nan),
            "fell": sum(r["fell"] for r in best),
            "gaits": {g: sum(r["gait"] == g for r in best) for g in dict.fromkeys(r["gait"] for r in best)},
            "limit_cycles": sum(r["limit_cycle"] == "limit cycle" for r in best),
            "p_vs_reference": math.nan if arm == reference else rank_test(sp, speeds(reference)),
            "score_median": float(np.median(own)) if own else math.nan,
            "p_score_vs_reference": math.nan if arm == reference else paired_test(own, ref),
        })
    return out


PHASES_MOVED = 0.02  # cycles: a final best whose relative phases moved less is still at the start's pattern


def development(folder: SweepFolder) -> dict:
    """Per arm, from each point's `summary.json`: how many final bests were crowned after the
    first stage, how many have phases (relative to the left arm's) moved from the start by at
    least PHASES_MOVED cycles, how many both, and how many stages crowned a new best."""
    from mjx_infant.jobs.runfolder import RunFolder

    out: dict = {}
    for p in points(folder):
        s = RunFolder(p.run_dir).summary()
        stages = s.get("stage_bests", [])
        if not stages:
            continue
        later = s["best_stage"] != s["stages"][0]
        moved = stages[-1]["moved"]["phases"] >= PHASES_MOVED
        a = out.setdefault(p.arm, {"seeds": 0, "after_first_stage": 0, "phases_moved": 0, "both": 0,
                                   "stages_improved": 0, "stages": 0})
        a["seeds"] += 1
        a["after_first_stage"] += later
        a["phases_moved"] += moved
        a["both"] += later and moved
        a["stages_improved"] += sum(st["beat_previous"] for st in stages[1:])
        a["stages"] += len(stages) - 1
    return out


def _terms(row: dict, name: str) -> Terms:
    """The objective's terms stored in a metrics row, `name` a format such as 'best_{}' or '{}_mean'
    (the terms U does not read are 0)."""
    used = ("tracking", "forward", "power", "eye_height", "fell", "nonfinite")
    return Terms(**{f: float(row[name.format(f)]) if f in used else 0.0 for f in Terms._fields})


def common_score(row: dict, final: objective.Weights, scales: objective.Scales) -> float:
    """U of a metrics row's best point (its stored terms) under the fixed weights `final`."""
    return float(objective.cost(_terms(row, "best_{}"), final, scales))


def contributions(metrics: list[dict], scales: objective.Scales, w: float) -> list[dict]:
    """Per stage (in order): the mean over its iterations of each weighted part of U
    (`objective.parts`), evaluated on the population's mean terms under that iteration's weights,
    and alpha's share of the tracking + progress part (what `alpha / w` becomes in effect)."""
    out = {}
    for m in metrics:
        wt = objective.Weights(alpha=m["alpha"], beta=m["beta"], w=w, eye=m["eye_weight"])
        parts = objective.parts(_terms(m, "{}_mean"), wt, scales)
        out.setdefault(m["stage_name"], []).append({k: float(v) for k, v in parts.items()})
    table = []
    for stage, rows in out.items():
        mean = {k: float(np.mean([r[k] for r in rows])) for k in objective.PARTS}
        a, b = abs(mean["tracking"]), abs(mean["progress"])
        table.append({"stage": stage, "iterations": len(rows), **mean,
                      "alpha_share": a / (a + b) if a + b > 0 else math.nan})
    return table


def final_weights(cfg: experiment.Config) -> objective.Weights:
    last = getattr(cfg.schedule.stages, cfg.schedule.order[-1])
    wt = objective.weights(last.alpha, last.eye, cfg.objective.w)
    return objective.Weights(*(float(v) for v in wt))


def report(sweep_dir: str | Path, rows: list[dict], reference: str = "paper", score_rows=()) -> Path:
    """Writes `study.json` (every row, the common scores and the tables), `study.md`,
    `study_curves.png` and `study_speeds.png` into the sweep folder; returns the markdown's path."""
    from mjx_infant.jobs.runfolder import RunFolder

    folder = SweepFolder(sweep_dir)
    ref_cfg = _reference_config(folder, reference)
    pts = points(folder)
    arms = list(dict.fromkeys(p.arm for p in pts))
    final, scales = final_weights(ref_cfg), objective.scales(ref_cfg.objective)
    curves = {arm: [] for arm in arms}
    for p in pts:
        m = RunFolder(p.run_dir).metrics()
        curves[p.arm].append([common_score(r, final, scales) for r in m])
    contrib = {arm: contributions(RunFolder(next(p.run_dir for p in pts if p.arm == arm)).metrics(), scales,
                                  ref_cfg.objective.w) for arm in arms}
    table = arm_table(rows, reference, score_rows)
    dev = development(folder)
    out = folder.path / "study.json"
    out.write_text(json.dumps({"rows": rows, "scores": list(score_rows), "arms": table, "development": dev,
                               "contributions": contrib,
                               "final_weights": final._asdict(),
                               "scales": {k: float(v) for k, v in scales._asdict().items()}}, indent=1, default=_json))
    _curve_figure(folder.path / "study_curves.png", curves, [r for r in score_rows if r["which"] == "given"])
    _speed_figure(folder.path / "study_speeds.png", rows, arms)
    md = folder.path / "study.md"
    md.write_text(_markdown(table, contrib, final, rows, reference, score_rows, dev))
    return md


def export(sweep_dir: str | Path, dest: str | Path) -> list[Path]:
    """Copies the study's small files into `dest` (no checkpoints): the sweep's own files, the
    study's outputs, and each point's config, metrics, summary, bests and, where `analyze` ran,
    its report, gait metrics and figures. Returns the files written."""
    import shutil

    from mjx_infant.jobs.runfolder import RunFolder

    folder, dest = SweepFolder(sweep_dir), Path(dest)
    names = ["sweep.yaml", "sweep.json", "summary.csv", "comparison.png", "study.json", "study.md",
             "study_curves.png", "study_speeds.png"]
    out = []
    for name in names:
        if (folder.path / name).is_file():
            dest.mkdir(parents=True, exist_ok=True)
            out.append(Path(shutil.copy2(folder.path / name, dest / name)))
    for p in points(folder):
        run, to = RunFolder(p.run_dir), dest / "points" / p.name
        files = [run.config_file, run.metrics_file, run.summary_file, run.best_params_file, run.chains_best_file,
                 run.report_file, run.gait_metrics_file, *sorted(run.figures.glob("*.png"))]
        for f in files:
            if f.is_file():
                target = to / f.relative_to(run.path)
                target.parent.mkdir(parents=True, exist_ok=True)
                out.append(Path(shutil.copy2(f, target)))
    return out


def _json(v):
    if isinstance(v, (np.floating, np.integer, np.bool_)):
        return v.item()
    raise TypeError(type(v))


def _fmt(v, spec=".3g"):
    return "-" if v is None or (isinstance(v, float) and not math.isfinite(v)) else format(v, spec)


def _markdown(table, contrib, final, rows, reference, score_rows=(), dev=None) -> str:
    lines = [f"Common final evaluation: every seed's final best and every chain's best, re-simulated for the "
             f"same time from the same start. Crawls: forward at least {CRAWL_DISTANCE} m in {CRAWL_SECONDS:g} s "
             "without falling. Intervals: 95 % Wilson. p: two-sided Mann-Whitney U of the seeds' speeds against "
             f"the `{reference}` arm. Score: the seeds' median common score (below; lower is better), and p: "
             f"two-sided Wilcoxon signed-rank test of the seeds' scores against the `{reference}` arm's, paired by "
             "seed.", "",
             "| arm | seeds crawling | 95 % CI | chains crawling | 95 % CI | speed median [IQR] m/s | p | score | "
             "p | fell | limit cycles | gaits |", "|---|---:|---|---:|---|---|---:|---:|---:|---:|---:|---|"]
    for a in table:
        lines.append(f"| {a['arm']} | {a['crawl']} / {a['seeds']} | [{_fmt(a['crawl_ci'][0], '.2f')}, "
                     f"{_fmt(a['crawl_ci'][1], '.2f')}] | {a['chain_crawl']} / {a['chains']} | "
                     f"[{_fmt(a['chain_crawl_ci'][0], '.2f')}, {_fmt(a['chain_crawl_ci'][1], '.2f')}] | "
                     f"{_fmt(a['speed_median'])} [{_fmt(a['speed_iqr'][0])}, {_fmt(a['speed_iqr'][1])}] | "
                     f"{_fmt(a['p_vs_reference'], '.2g')} | {_fmt(a['score_median'])} | "
                     f"{_fmt(a['p_score_vs_reference'], '.2g')} | {a['fell']} | {a['limit_cycles']} | "
                     + ", ".join(f"{g} {n}" for g, n in a["gaits"].items()) + " |")
    if dev:
        lines += ["", "What the search moved, per arm: final bests crowned after the first stage (by the race on fresh "
                  f"rollouts), final bests whose phases moved at least {PHASES_MOVED} cycle from the start (relative "
                  "to the left arm's), both, and the stage changes after which a stage crowned a new best:", "",
                  "| arm | found after stage 1 | phases moved | both | stages that improved |", "|---|---:|---:|---:|---:|"]
        for arm, d in dev.items():
            lines.append(f"| {arm} | {d['after_first_stage']} / {d['seeds']} | {d['phases_moved']} / {d['seeds']} | "
                         f"{d['both']} / {d['seeds']} | {d['stages_improved']} / {d['stages']} |")
    lines += ["", "Each seed's final best:", "",
              "| arm | seed | crawls | forward in 5 s m | fell at s | gait | D % | stride CV | roll | speed m/s | CoT |",
              "|---|---|---|---:|---:|---|---:|---:|---|---:|---:|"]
    for r in rows:
        if r["which"] in ("best", "given"):
            lines.append(f"| {r['arm']} | {r['seed'] if r['which'] == 'best' else 'given'} | {'yes' if r['crawls'] else 'no'} | {r['forward_5s']:.3f} | "
                         f"{_fmt(r['fall_time'], '.2f')} | {r['gait']} | {_fmt(r['diagonality'], '.0f')} | "
                         f"{_fmt(r['stride_cv_max'], '.2f')} | {r['limit_cycle']} | {_fmt(r['speed'])} | "
                         f"{_fmt(r['cost_of_transport'])} |")
    if score_rows:
        lines += ["", f"Common score: U under the final weights on fresh rollouts of the training length, mean and "
                  f"SD over {SCORE_KEYS} initial-state draws, and the fraction of them that fell (lower U is better):",
                  "", "| arm | seed | score | SD | fell |", "|---|---|---:|---:|---:|"]
        for r in score_rows:
            lines.append(f"| {r['arm']} | {r['seed'] if r['which'] == 'best' else 'given'} | {r['score']:.3f} | "
                         f"{r['score_sd']:.3f} | {r['fell_rate']:.2f} |")
    lines += ["", "Weighted terms of U per stage (means over the stage's iterations of the population's mean terms "
              "under that iteration's weights; `alpha share` = |tracking| / (|tracking| + |progress|), what "
              "alpha / w becomes in effect), first seed of each arm:", ""]
    for arm, stages in contrib.items():
        lines += [f"**{arm}**", "", "| stage | iterations | alpha tracking | beta progress | w power | eye | fall | "
                  "non-finite | alpha share |", "|---|---:|---:|---:|---:|---:|---:|---:|---:|"]
        for s in stages:
            lines.append(f"| {s['stage']} | {s['iterations']} | " + " | ".join(_fmt(s[k]) for k in objective.PARTS)
                         + f" | {_fmt(s['alpha_share'], '.2f')} |")
        lines.append("")
    lines.append(f"Learning curves (`study_curves.png`): U of each run's best point under the `{reference}` arm's "
                 f"last-stage weights (alpha {final.alpha:g}, beta {final.beta:g}, eye {final.eye:g}).")
    return "\n".join(lines) + "\n"


def _curve_figure(path: Path, curves: dict, given=()) -> None:
    plt = figures.pyplot()
    fig, ax = plt.subplots(figsize=(8, 4.5))
    for i, (arm, runs) in enumerate(curves.items()):
        n = min(len(c) for c in runs) if runs else 0
        if not n:
            continue
        y = np.asarray([c[:n] for c in runs])
        med, lo, hi = np.median(y, 0), np.percentile(y, 25, 0), np.percentile(y, 75, 0)
        ax.plot(np.arange(n), med, color=f"C{i}", label=f"{arm} (median of {len(runs)})")
        ax.fill_between(np.arange(n), lo, hi, color=f"C{i}", alpha=0.2)
    for j, g in enumerate(given):  # a parameter set the search did not start from, on the same score
        ax.axhline(g["score"], color="k", ls=("--", ":", "-.")[j % 3], lw=1, label=f"{g['arm']} (common score)")
    ax.set_xlabel("SA iteration")
    ax.set_ylabel("common score (U under the final weights)")
    ax.set_title("Learning curves: median and IQR over seeds", fontsize=10)
    ax.legend(fontsize=8)
    figures.save_figure(fig, path)


def _speed_figure(path: Path, rows: list[dict], arms: list[str]) -> None:
    plt = figures.pyplot()
    fig, ax = plt.subplots(figsize=(7, 4))
    for i, arm in enumerate(arms):
        for kind, marker, size in (("chain", ".", 12), ("best", "o", 40)):
            r = [x for x in rows if x["arm"] == arm and x["which"] == kind]
            y = [x["forward_5s"] for x in r]
            jitter = np.random.default_rng(i).uniform(-0.15, 0.15, len(y))
            ax.scatter(i + jitter, y, s=size, marker=marker, color=f"C{i}", alpha=0.5 if kind == "chain" else 0.9,
                       label=None if i else ("every chain's best" if kind == "chain" else "each seed's final best"))
    ax.axhline(CRAWL_DISTANCE, color="k", lw=0.8, ls="--", label=f"crawl threshold ({CRAWL_DISTANCE} m)")
    ax.set_xticks(range(len(arms)), arms)
    ax.set_ylabel(f"forward in the first {CRAWL_SECONDS:g} s [m]")
    ax.legend(fontsize=8)
    figures.save_figure(fig, path)
