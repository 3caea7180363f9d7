"""The tiny develop run the job tests share: 4 chains, 0.6 s episodes, 4 stages x 2 iterations, a
chunk of 2, a checkpoint every 2, on the MuJoCo C engine (MJX's JAX backend: 2 chains on 0.2 s
episodes, since its compile dominates);
how to run it in this process or as a subprocess, and how to compare two run folders bit for bit."""
import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).parents[1]
TINY = ["anneal.population=4", "episode.seconds=0.6", "schedule.stages.tones.iterations=2",
        "schedule.stages.primitive.iterations=2", "schedule.stages.efficient.iterations=2",
        "schedule.stages.bipedal.iterations=2", "run.chunk=2", "run.checkpoint_every=2", "schedule.ramp=1",
        "anneal.islands=[start, trot]"]  # quick.yaml's four islands, halved: the JAX engine's 2 chains split too
# Per engine, what it runs on top of TINY.
ENGINE_SETS = {"auto": [], "c": [], "jax": ["episode.seconds=0.2", "anneal.population=2"]}


def sets(cache, engine):
    return TINY + ENGINE_SETS[engine] + [f"run.compile_cache={cache}", f"sim.impl={engine}"]


def set_args(cache, engine="c"):
    """`--set KEY=VALUE` arguments of the tiny run."""
    return [a for s in sets(cache, engine) for a in ("--set", s)]


def argv(*args, cache, engine="auto"):
    """The CLI's arguments: `develop` runs configs/quick.yaml with the tiny run's settings."""
    tiny = [str(ROOT / "configs/quick.yaml"), *set_args(cache, engine)] if args[0] == "develop" else []
    return [args[0], *tiny, *args[1:]]


def cmd(*args, cache, engine="auto"):
    return [sys.executable, "-m", "mjx_infant.cli", *argv(*args, cache=cache, engine=engine)]


def job(*args, cache, engine="auto"):
    """The command in this process, where a job run again with the same program reuses it
    (`jobs.develop._compiled`): for what needs no process of its own (no signal, no terminal)."""
    from mjx_infant import cli

    code = cli.main(argv(*args, cache=cache, engine=engine))
    if code != 0:
        raise AssertionError(f"{args} exited {code}")


def run(*args, cache, engine="auto", check=True):
    out = subprocess.run(cmd(*args, cache=cache, engine=engine), cwd=ROOT, capture_output=True, text=True, timeout=600)
    if check and out.returncode != 0:
        raise AssertionError(f"{args} exited {out.returncode}:\n{out.stderr[-3000:]}")
    return out


def results(run_dir):
    summary = json.loads((run_dir / "summary.json").read_text())
    metrics = [json.loads(line) for line in (run_dir / "metrics.jsonl").read_text().splitlines()]
    return summary, metrics


def same(a, b, iterations=8):
    (sa, ma), (sb, mb) = results(a), results(b)
    assert [m["iteration"] for m in mb] == list(range(iterations))  # no iteration repeated or lost
    assert ma == mb  # every metric of every iteration, bit for bit (JSON keeps full float precision)
    for k in ("best_U_mean", "best_terms", "best_params", "iterations_done", "finished"):
        assert sa[k] == sb[k], k
    assert (a / "best_params.json").read_text() == (b / "best_params.json").read_text()
