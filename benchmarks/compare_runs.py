"""How two run folders' results differ: metrics.jsonl per key, and best_params.json.

    python benchmarks/compare_runs.py RUN_A RUN_B [--label TEXT]

Prints one markdown block: whether each file is byte-identical, and for every metric that differs,
the first iteration where it does and the largest relative difference. Used by the GPU scripts to
say what a stop and resume (or a second identical run) changes.
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path


def compare(a: Path, b: Path) -> list[str]:
    files = {f: [(d / f).read_text() for d in (a, b)] for f in ("metrics.jsonl", "best_params.json")}
    lines = [f"- {f}: {'identical bytes' if x == y else 'differ'}" for f, (x, y) in files.items()]
    ra, rb = ([json.loads(line) for line in text.splitlines() if line] for text in files["metrics.jsonl"])
    lines.append(f"- iterations: {len(ra)} vs {len(rb)}")
    for k in sorted(ra[0]):
        pairs = [(i, x[k], y[k]) for i, (x, y) in enumerate(zip(ra, rb)) if x[k] != y[k]]
        if not pairs:
            continue
        rel = [abs(u - v) / max(abs(u), 1e-12) for _, u, v in pairs if isinstance(u, (int, float)) and isinstance(v, (int, float))]
        worst = f", largest relative difference {max(rel):.3g}" if rel else ""
        lines.append(f"- `{k}` differs at {len(pairs)} of {len(ra)} iterations, first at {pairs[0][0]}{worst}")
    return lines


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a", type=Path)
    ap.add_argument("b", type=Path)
    ap.add_argument("--label", default=None)
    args = ap.parse_args()
    print(f"{args.label or f'{args.a} vs {args.b}'}:")
    print("\n".join(compare(args.a, args.b)))


if __name__ == "__main__":
    main()
