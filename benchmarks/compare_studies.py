"""One arm of two exported studies side by side (`mjx-infant study ... --export DIR` writes study.json).

    python benchmarks/compare_studies.py A/study.json B/study.json [--arm paper] [--labels A B]

For two independent sweeps of the same design that differ in one setting (the optimiser, say):
seeds and chain bests that crawl, falls within the evaluation, roll limit cycles, gaits, and the
seeds' median common score and speed, with a two-sided Mann-Whitney U test of each (unpaired: the
two sweeps share seed numbers, not random numbers, once their searches diverge). Both studies'
scores must be under the same final weights and scales, which the script checks.
"""
from __future__ import annotations

import argparse
import collections
import json
from pathlib import Path

import numpy as np

from mjx_infant.analysis import statistics


def summary(data: dict, arm: str) -> dict:
    best = [r for r in data["rows"] if r["arm"] == arm and r["which"] == "best"]
    chains = [r for r in data["rows"] if r["arm"] == arm and r["which"] == "chain"]
    scores = [r["score"] for r in data["scores"] if r["arm"] == arm and r["which"] == "best"]
    if not best:
        raise SystemExit(f"no arm {arm!r} in the study (arms: {sorted({r['arm'] for r in data['rows']})})")
    gaits = collections.Counter(r["gait"] for r in best)
    return {"seeds crawling": f"{sum(r['crawls'] for r in best)} / {len(best)}",
            "chain bests crawling": f"{sum(r['crawls'] for r in chains)} / {len(chains)}",
            "fell within the evaluation": sum(r["fell"] for r in best),
            "roll limit cycles": sum(r["limit_cycle"] == "limit cycle" for r in best),
            "gaits": ", ".join(f"{g} {n}" for g, n in gaits.most_common()),
            "score": scores, "speed": [r["speed_m_per_s"] for r in best]}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a", type=Path)
    ap.add_argument("b", type=Path)
    ap.add_argument("--arm", default="paper")
    ap.add_argument("--labels", nargs=2, default=None)
    args = ap.parse_args()
    data = [json.loads(p.read_text()) for p in (args.a, args.b)]
    for key in ("final_weights", "scales"):
        if data[0][key] != data[1][key]:
            raise SystemExit(f"the studies' {key} differ, so their scores do not compare: {data[0][key]} vs {data[1][key]}")
    a, b = (summary(d, args.arm) for d in data)
    la, lb = args.labels or (str(args.a.parent), str(args.b.parent))
    print(f"| arm `{args.arm}` | {la} | {lb} | p (Mann-Whitney U) |")
    print("|---|---|---|---:|")
    for key in ("seeds crawling", "chain bests crawling", "fell within the evaluation", "roll limit cycles", "gaits"):
        print(f"| {key} | {a[key]} | {b[key]} | |")
    for key, unit in (("score", ""), ("speed", " m/s")):
        med = [f"{np.median(x[key]):.3g} [{np.percentile(x[key], 25):.3g}, {np.percentile(x[key], 75):.3g}]"
               for x in (a, b)]
        print(f"| {key}{unit}, median [IQR] | {med[0]} | {med[1]} | {statistics.rank_test(a[key], b[key]):.3f} |")


if __name__ == "__main__":
    main()
