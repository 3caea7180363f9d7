"""Throughput versus population from a folder of raw GPU outputs (what the GPU scripts wrote to $OUT).

    python benchmarks/plot_results.py benchmarks/results/h100-2026-12-15

Reads the markdown tables of `bench_gpu.md` (engine, batch, steps/s) and of `sa_gpu.md` /
`sa_scale.md` (population, physics steps/s of SA iterations) and writes `throughput.png` beside
them: MJX physics, the closed loop and SA iterations against batch, MuJoCo C on the host as a band.
"""
from __future__ import annotations

import argparse
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def rows(path: Path) -> list[list[str]]:
    """The data rows of every markdown table in `path` (header and rule lines skipped)."""
    if not path.exists():
        return []
    tables = [line for line in path.read_text().splitlines() if line.startswith("|")]
    cells = [[c.strip() for c in line.strip().strip("|").split("|")] for line in tables]
    return [c for c in cells if len(c) > 1 and c[1].replace(",", "").isdigit()]


def number(cell: str) -> float:
    return float(cell.replace(",", ""))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("folder", type=Path)
    args = ap.parse_args()
    series: dict[str, dict[int, float]] = {}
    for r in rows(args.folder / "bench_gpu.md"):  # engine | batch | steps | steady s | steps/s | compile s
        series.setdefault(r[0], {})[int(number(r[1]))] = number(r[4])
    for name in ("sa_gpu.md", "sa_scale.md"):  # devices | population | episode s | ... | physics steps/s
        for r in rows(args.folder / name):
            series.setdefault(f"SA iterations, {r[2]} s episodes", {})[int(number(r[1]))] = number(r[-1])
    if not series:
        raise SystemExit(f"{args.folder}: no bench_gpu.md, sa_gpu.md or sa_scale.md tables found")
    card = (args.folder / "card.txt").read_text().split(",")[0] if (args.folder / "card.txt").exists() else "GPU"
    fig, ax = plt.subplots(figsize=(6.4, 4.0), constrained_layout=True)
    for name, pts in series.items():
        xs = sorted(pts)
        if name.startswith("mujoco C"):
            ax.axhspan(min(pts.values()), max(pts.values()), color="0.8", label=f"{name}, batch {xs[0]}-{xs[-1]}")
        else:
            ax.plot(xs, [pts[x] for x in xs], "o-", label=name)
    ax.set_xscale("log", base=2)
    ax.set_xlabel("batch / population (chains)")
    ax.set_ylabel("physics steps per second")
    ax.set_title(f"{card}: throughput of the 28-DOF infant body")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    out = args.folder / "throughput.png"
    fig.savefig(out, dpi=120)
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
