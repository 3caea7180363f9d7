"""The study's statistics: binomial intervals, rank tests, and the per-arm table of a study's
evaluated rows (`evaluation.evaluate`) and common scores (`evaluation.scores`)."""
from __future__ import annotations

import math

import numpy as np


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


def arm_table(rows: list[dict], reference: str, score_rows=()) -> list[dict]:
    """Per arm: success rates with Wilson intervals, speeds and the rank test against `reference`;
    with `score_rows`, the seeds' common scores and a signed-rank test against `reference`'s,
    paired by seed (the same seed is the same start, search random numbers and rollout noise)."""
    arms = list(dict.fromkeys(r["arm"] for r in rows if r["which"] != "given"))
    by_seed = {(r["arm"], r["seed"]): r["score"] for r in score_rows if r["which"] == "best"}

    def paired(arm):
        seeds = [sd for (a, sd) in by_seed if a == arm and (reference, sd) in by_seed]
        return [by_seed[(arm, sd)] for sd in seeds], [by_seed[(reference, sd)] for sd in seeds]

    def speeds(arm):  # a seed whose speed is undefined counts as standing still
        return [r["speed_m_per_s"] if r["speed_m_per_s"] is not None else 0.0
                for r in rows if r["arm"] == arm and r["which"] == "best"]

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
