"""The `mjx-infant` command line. It owns its process: it picks the headless renderer, keeps
orbax's per-save log lines and MJX's optional-backend notice off the terminal, remembers a Ctrl-C
that arrives while a job starts (`jobs.interrupts`), prints a `ConfigError` or `UsageError`
as one line with exit status 2 (out of memory too; Ctrl-C: one line, status 130), and the
package's own warnings as one line each."""
from __future__ import annotations

import argparse
import contextlib
import ctypes.util
import io
import logging
import os
import shlex
import sys
import warnings
from pathlib import Path

from mjx_infant.errors import ConfigError, UsageError
from mjx_infant.jobs import interrupts


def default_gl() -> None:
    """Headless EGL for this process unless MUJOCO_GL is set. mujoco reads it once, at its first
    import, so this runs before anything imports mujoco. Where there is no libEGL (the GPU image),
    mujoco's import itself fails under "egl", so rendering is turned off instead."""
    if "MUJOCO_GL" not in os.environ:
        os.environ["MUJOCO_GL"] = "egl" if ctypes.util.find_library("EGL") else "disable"


def _own_process() -> None:
    default_gl()
    logging.getLogger("absl").setLevel(logging.WARNING)  # orbax logs every save at INFO
    # a failed save's tasks are collected at exit as "Task exception was never retrieved", after the
    # job log has the error (jobs/checkpoint.py); asyncio serves only orbax here
    logging.getLogger("asyncio").setLevel(logging.CRITICAL)
    with contextlib.redirect_stdout(io.StringIO()):  # "Failed to import warp" without warp-lang: expected
        import mujoco.mjx  # noqa: F401


@contextlib.contextmanager
def _one_line_warnings():
    """The package's warnings shown as `mjx-infant: warning: ...` (Python's own display adds the
    file, the line number and the source line), while the command runs; others as before. Only
    their display changes: they stay warnings, for filters and whoever records them."""
    default, package = warnings.formatwarning, Path(__file__).resolve().parent

    def one_line(message, category, filename, lineno, line=None):
        if Path(filename).resolve().is_relative_to(package):
            return f"mjx-infant: warning: {message}\n"
        return default(message, category, filename, lineno, line)

    warnings.formatwarning = one_line
    try:
        yield
    finally:
        warnings.formatwarning = default


def _set_arg(p: argparse.ArgumentParser, help: str) -> None:
    p.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE", help=help)


def _config_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("config", nargs="?", default=None, help="YAML config (default: built-in defaults)")
    _set_arg(p, "override a config value, e.g. --set floor.stiffness=2e4 (repeatable)")


def cmd_model(args) -> int:
    from mjx_infant import experiment
    from mjx_infant.model import body

    cfg = experiment.load(args.config, args.overrides)
    out = Path(args.out)
    if out.exists() and not args.force:
        raise UsageError(f"{out} exists; pass --force to overwrite it")
    out.write_text(body.to_xml(cfg.body, cfg.floor, cfg.sim))
    model = body.build_model(cfg.body, cfg.floor, cfg.sim)
    print(f"wrote {out}: {model.nu} actuated joints, {model.body_mass.sum():.2f} kg, "
          f"{len(body.CANDIDATES)} contact candidates")
    return 0


def cmd_bench(args) -> int:
    from mjx_infant.jobs import bench

    bench.run(args.config, args.overrides, args.batch, args.steps, args.repeats, args.closed_loop or [],
              args.c_threads, args.c_batch, args.append, "mjx-infant bench " + shlex.join(sys.argv[2:]))
    return 0


def cmd_simulate(args) -> int:
    from mjx_infant.jobs import simulate

    print(simulate.simulate(args.config, args.overrides, args.params, args.seconds, args.seed, args.out, args.force))
    return 0


def _distributed_args(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("several hosts (one process per host, the same command on each)")
    g.add_argument("--distributed", action="store_true",
                   help="join a multi-process run with jax.distributed.initialize (auto-detected on SLURM, "
                        "Open MPI...; else give the three options below)")
    g.add_argument("--coordinator", default=None, metavar="HOST:PORT", help="process 0's address")
    g.add_argument("--num-processes", type=int, default=None)
    g.add_argument("--process-id", type=int, default=None)


def _join(args) -> None:
    if args.distributed:
        from mjx_infant.jobs import processes

        processes.initialize(args.coordinator, args.num_processes, args.process_id)


def cmd_develop(args) -> int:
    from mjx_infant.jobs import develop

    _join(args)
    return develop.start(args.config, args.overrides, args.run_dir, args.overwrite, args.max_iterations)


def cmd_resume(args) -> int:
    from mjx_infant.analysis import sweep_summary
    from mjx_infant.jobs import develop, runfolder, sweep

    _join(args)
    if runfolder.is_sweep(args.run_dir):
        return sweep.resume(args.run_dir, args.max_iterations, after_group=sweep_summary.write,
                            accept_changes=args.accept_changes)
    return develop.resume(args.run_dir, args.max_iterations, accept_changes=args.accept_changes)


def cmd_sweep(args) -> int:
    from mjx_infant.analysis import sweep_summary
    from mjx_infant.jobs import sweep

    _join(args)
    return sweep.start(args.sweep, args.sweep_dir, args.overwrite, args.overrides, args.max_iterations, args.plan,
                       after_group=sweep_summary.write)


def cmd_analyze(args) -> int:
    from mjx_infant.analysis import report

    path = report.analyze(args.run_dir, seconds=args.seconds, out=args.out)
    print(f"wrote {path} and {path.parent / 'figures'}/*.png")
    return 0


def cmd_study(args) -> int:
    from mjx_infant.analysis import evaluation, study

    if args.seconds < evaluation.CRAWL_SECONDS:
        raise UsageError(f"--seconds {args.seconds:g}: the crawl criterion needs at least "
                         f"{evaluation.CRAWL_SECONDS:g} s")
    stopped = study.unfinished(args.sweep_dir, allow=args.allow_unfinished)
    what = "every point's best" if args.no_chains else "every point's best and every chain's"
    print(f"re-simulating {what} for {args.seconds:g} s ...", flush=True)
    rows = evaluation.evaluate(args.sweep_dir, seconds=args.seconds, chains=not args.no_chains,
                               compare=args.compare, reference=args.reference)
    print(f"common scores: {evaluation.SCORE_KEYS} rollouts of every point's best at its training length ...",
          flush=True)
    score_rows = evaluation.scores(args.sweep_dir, compare=args.compare, reference=args.reference)
    path = study.report(args.sweep_dir, rows, reference=args.reference, score_rows=score_rows,
                        unfinished_points=stopped)
    print(f"wrote {path}, study.json, study_curves.png and study_speeds.png in {path.parent}")
    if args.export:
        print(f"copied {len(study.export(args.sweep_dir, args.export))} files (no checkpoints or metrics.jsonl) to {args.export}")
    return 0


def _start_set(items: list[str]) -> dict[str, float]:
    """--start-set NAME=VALUE items as {name: value}; a malformed one is refused by name."""
    out = {}
    for item in items:
        name, _, value = item.partition("=")
        try:
            out[name.strip()] = float(value)
        except ValueError:  # no '=', or not a number after it
            raise UsageError(f"--start-set {item!r}: expected NAME=NUMBER, e.g. twist=0") from None
    return out


def cmd_landscape(args) -> int:
    from mjx_infant.analysis import landscape as report, sweep_summary
    from mjx_infant.jobs import landscape

    shape = landscape.layout(args.grid, args.line, args.cells)
    if not args.report_only:
        code = landscape.run(args.config, args.out, shape, args.ratios, args.iterations, args.start,
                             args.overrides, args.searches, after_group=sweep_summary.write,
                             start_set=_start_set(args.start_set))
        if code:
            return code
    print(f"scoring every point's final and half-budget bests ({args.keys} rollouts each) and watching its contacts "
          f"for {args.seconds:g} s ...",
          flush=True)
    path = report.report(args.out, keys=args.keys, seconds=args.seconds)
    print(f"wrote {path}, landscape_scores.json and landscape.png in {path.parent}")
    return 0


def cmd_render(args) -> int:
    from mjx_infant.analysis import render, results

    render.require_gl()
    out = Path(args.out)
    if out.suffix not in (".mp4", ".gif"):
        raise UsageError(f"--out {out}: the video must end in .mp4 or .gif")
    if out.exists() and not args.force:
        raise UsageError(f"{out} exists; pass --force to overwrite it")
    run = results.load(args.run_dir)
    inf, sims = results.resimulate(run, which=(args.params,), seconds=args.seconds)
    tr = sims[args.params][1]
    images = render.frames(inf.model, tr["qpos"], tr["time"], render.at_fps(tr["time"], args.fps),
                           args.height, args.width)
    render.write_video(out, images, args.fps)
    print(f"wrote {out}: {len(images)} frames at {args.fps:g} fps ({len(images) / args.fps:.2f} s), "
          f"{args.params} parameters of {run.path}")
    return 0


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="mjx-infant", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)

    p = sub.add_parser("model", help="write the infant body as MJCF (opens in MuJoCo's viewer)")
    _config_args(p)
    p.add_argument("--out", required=True, help="output .xml path")
    p.add_argument("--force", action="store_true", help="overwrite an existing file")
    p.set_defaults(func=cmd_model)

    p = sub.add_parser("bench", help="batched MJX physics steps/s versus batch size, and MuJoCo C's threaded rollout")
    _config_args(p)
    p.add_argument("--batch", type=int, nargs="+", default=[1, 16, 64], help="MJX batch sizes")
    p.add_argument("--steps", type=int, default=200, help="physics steps per rollout")
    p.add_argument("--repeats", type=int, default=3, help="timed repeats after the compile call (best is kept)")
    p.add_argument("--c-threads", type=int, default=-1, help="MuJoCo C threads (-1: all cores, 0: skip C)")
    p.add_argument("--c-batch", type=int, nargs="+", default=None, help="batch sizes for C (default: --batch)")
    p.add_argument("--closed-loop", type=int, nargs="+", default=None, metavar="BATCH",
                   help="also time closed-loop rollouts (CPG, IK, PD, reflex, physics) at these population "
                        "sizes, on MJX and (unless --c-threads 0) on the MuJoCo C engine")
    p.add_argument("--append", default=None, metavar="FILE", help="append the markdown report to FILE")
    p.set_defaults(func=cmd_bench)

    p = sub.add_parser("simulate", help="one rollout with traces: terms.json and traces.npz")
    _config_args(p)
    p.add_argument("--params", default=None, help="parameter JSON (default: the middle of every bound)")
    p.add_argument("--seconds", type=float, default=None, help="episode length (overrides episode.seconds)")
    p.add_argument("--seed", type=int, default=0, help="PRNG seed of the initial-state noise")
    p.add_argument("--out", required=True, help="output folder")
    p.add_argument("--force", action="store_true", help="overwrite files in a non-empty output folder")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("develop", help="developmental simulated annealing through the stage schedule")
    p.add_argument("config", help="YAML config, e.g. configs/quick.yaml")
    _set_arg(p, "override a config value (repeatable)")
    p.add_argument("--run-dir", default=None, help="run folder (default: runs/<config>-<time>)")
    p.add_argument("--overwrite", action="store_true", help="start an existing run folder again from scratch")
    p.add_argument("--max-iterations", type=int, default=None, metavar="N",
                   help="stop (resumably) after about N iterations, at a chunk boundary")
    _distributed_args(p)
    p.set_defaults(func=cmd_develop)

    p = sub.add_parser("sweep", help="a grid of develop runs; numeric axes run as one vmapped program")
    p.add_argument("sweep", help="sweep YAML, e.g. configs/sweeps/stage_order.yaml")
    _set_arg(p, "override a config value in every point, after the sweep's own (repeatable)")
    p.add_argument("--sweep-dir", default=None, help="sweep folder (default: runs/sweep-<name>-<time>)")
    p.add_argument("--overwrite", action="store_true", help="start an existing sweep folder again from scratch")
    p.add_argument("--max-iterations", type=int, default=None, metavar="N",
                   help="stop (resumably) after about N iterations of the group in flight")
    p.add_argument("--plan", action="store_true", help="print the points and their groups, run nothing")
    _distributed_args(p)
    p.set_defaults(func=cmd_sweep)

    p = sub.add_parser("resume", help="continue a stopped develop run or sweep from its last checkpoint")
    p.add_argument("run_dir", help="a run folder or a sweep folder")
    p.add_argument("--max-iterations", type=int, default=None, metavar="N",
                   help="stop (resumably) after about N more iterations, at a chunk boundary")
    p.add_argument("--accept-changes", action="store_true",
                   help="go on although config.yaml (its numbers, not its shapes) or the code changed since the run "
                        "started; the changes are recorded in job.log and fingerprint.json")
    _distributed_args(p)
    p.set_defaults(func=cmd_resume)

    p = sub.add_parser("analyze", help="gait metrics, the paper's figures and report.md for a run folder")
    p.add_argument("run_dir")
    p.add_argument("--seconds", type=float, default=None, help="re-simulation length (default: the run's episode)")
    p.add_argument("--out", default=None, metavar="DIR",
                   help="write figures/, gait_metrics.json and report.md to DIR (default: the run folder)")
    p.set_defaults(func=cmd_analyze)

    p = sub.add_parser("study", help="the common final evaluation of a sweep of arms x seeds: study.md, study.json")
    p.add_argument("sweep_dir", help="a sweep folder whose sweep has an axis named 'arm'")
    p.add_argument("--seconds", type=float, default=10.0, help="re-simulation length (default 10 s)")
    p.add_argument("--reference", default="paper", help="the arm the others are tested against (default: paper)")
    p.add_argument("--no-chains", action="store_true", help="re-simulate only each point's best, not every chain's")
    p.add_argument("--allow-unfinished", action="store_true",
                   help="study a sweep some of whose points stopped before the end, naming them as unfinished")
    p.add_argument("--compare", action="append", default=[], metavar="PARAMS_JSON",
                   help="also evaluate and score this parameter set under the reference arm's config "
                        "(repeatable), e.g. configs/params/diagonal.json")
    p.add_argument("--export", default=None, metavar="DIR",
                   help="then copy the study's small files (no checkpoints or metrics.jsonl) to DIR, e.g. results/stage_order")
    p.set_defaults(func=cmd_study)

    p = sub.add_parser("landscape", help="the phase landscape: a gains-only search per phase pattern, scored, "
                                         "with what its contacts do")
    p.add_argument("config", help="the base config, e.g. configs/study/base.yaml")
    p.add_argument("--out", required=True, help="the landscape folder (an existing one resumes)")
    p.add_argument("--grid", type=int, default=None, help="the 2-D grid, in steps per cycle of each relative phase "
                                                          "(default 8, unless --line)")
    p.add_argument("--line", type=int, default=None, help="instead of the grid: the symmetrical-gait line in 1/LINE-"
                                                          "cycle steps of D, plus the pronk and the bound (e.g. 16)")
    p.add_argument("--cells", nargs="+", default=[], metavar="NAME",
                   help="with --line: only these of its cells, e.g. --cells d37.5 d43.75 d50 (default: all)")
    p.add_argument("--searches", type=int, default=1, help="independent gains searches per cell (seeds; default 1)")
    p.add_argument("--ratios", type=float, nargs="+", default=[0.5, 1.0, 2.0],
                   help="progress:power ratios relative to the config's calibrated scales (default 0.5 1 2)")
    p.add_argument("--iterations", type=int, default=30, help="search iterations per cell (default 30)")
    p.add_argument("--start", default="", help="params JSON whose gains every cell starts from (default: the middle)")
    p.add_argument("--start-set", action="append", default=[], metavar="NAME=VALUE",
                   help="change one of the start's scalars (kpb, kdb, gamma_b, twist) in every cell, e.g. "
                        "--start-set twist=0 (repeatable)")
    _set_arg(p, "override a config value in every cell, e.g. --set anneal.population=4 (repeatable)")
    p.add_argument("--keys", type=int, default=8, help="fresh rollouts per score (default 8)")
    p.add_argument("--seconds", type=float, default=10.0, help="length of the rollout whose contacts are read")
    p.add_argument("--report-only", action="store_true", help="only (re)write the report of a finished landscape")
    p.set_defaults(func=cmd_landscape)

    p = sub.add_parser("render", help="a video of the crawl (headless: MUJOCO_GL=egl)")
    p.add_argument("run_dir")
    p.add_argument("--params", choices=("best", "initial"), default="best")
    p.add_argument("--out", required=True, help="crawl.mp4 or crawl.gif")
    p.add_argument("--seconds", type=float, default=None, help="length (default: the run's episode)")
    p.add_argument("--fps", type=float, default=30.0)
    p.add_argument("--height", type=int, default=360)
    p.add_argument("--width", type=int, default=480)
    p.add_argument("--force", action="store_true", help="overwrite an existing video")
    p.set_defaults(func=cmd_render)

    args = parser.parse_args(argv)
    if any(b < 1 for b in getattr(args, "batch", [1])) or getattr(args, "steps", 1) < 1:
        parser.error("--batch and --steps must be positive")
    try:
        interrupts.install()
        _own_process()
        with _one_line_warnings():
            return args.func(args)
    except (ConfigError, UsageError) as e:
        print(f"mjx-infant: error: {e}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # before a job's own handler is set (imports, compiling), or a second Ctrl-C
        print("mjx-infant: interrupted; what the job had saved stays", file=sys.stderr)
        return 130
    except Exception as e:
        if not _out_of_memory(e):
            raise
        first = next((line for line in str(e).splitlines() if line.strip()), type(e).__name__)
        print(f"mjx-infant: error: out of memory ({first[:200]}); lower anneal.population, episode.seconds or the "
              "points per sweep group", file=sys.stderr)
        return 2
    finally:
        interrupts.forget_unhandled()  # the status returned here is the process's, even under `python -m`


def _out_of_memory(e: BaseException) -> bool:
    """Whether XLA or numpy ran out of memory (XLA raises its runtime error, not MemoryError)."""
    return isinstance(e, MemoryError) or (type(e).__name__ in ("XlaRuntimeError", "JaxRuntimeError")
                                          and "RESOURCE_EXHAUSTED" in str(e))


if __name__ == "__main__":
    sys.exit(main())
