"""The run folder and the sweep folder: every file name is spelled here and nowhere else.

A run folder (`runs/README.md` describes each file): `config.yaml` (the resolved config),
`checkpoints/` (orbax), `checkpoints-broken/` (unreadable steps set aside), `metrics.jsonl` (a
row per iteration), `summary.json`, `best_params.json`, `chains_best.npz` (each chain's best),
`job.log` (details of what went wrong), `fingerprint.json` (what the run depends on, checked on resume),
`job.lock` (while a job uses the folder), and what `mjx-infant analyze` adds: `figures/`,
`report.md`, `gait_metrics.json`. A sweep folder holds `sweep.yaml`, `sweep.json`,
`points/<name>/` (run folders), `summary.csv`, `comparison.png` and its own `job.lock`.
"""
from __future__ import annotations

import json
import os
import shutil
import sys
import time
import warnings
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from mjx_infant import config, experiment
from mjx_infant.errors import ConfigError, UsageError
from mjx_infant.jobs import fingerprint, processes

LOCK = "job.lock"  # in a run folder and in a sweep folder


def _json_lines(path: Path):
    """(line number, line, its row or None where it does not parse, whether it is the last line and
    cut short: no newline after it, as a job killed while writing it or a full disk leaves it) of
    each non-empty line of a JSON-lines file."""
    lines = Path(path).read_text().split("\n")
    for i, line in enumerate(lines):
        if line:
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                row = None
            yield i + 1, line, row, i == len(lines) - 1


def read_jsonl(path: Path) -> list[dict]:
    """The rows of a JSON-lines file. A last line cut short is left out with a warning; any other
    line that does not parse is a UsageError naming the file and the line."""
    rows = []
    for number, _, row, torn in _json_lines(path):
        if row is None and torn:
            warnings.warn(f"{path}: its last line ({number}) is cut short, as a killed job or a full disk leaves it; "
                          f"read the {len(rows)} rows before it", stacklevel=2)
        elif row is None:
            raise UsageError(f"{path}: line {number} is not JSON; the file is damaged")
        else:
            rows.append(row)
    return rows


def _write_atomic(path: Path, text: str) -> None:
    """Replaces `path` only once the new text is wholly on disk: a full disk leaves the old file."""
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "w") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError:
        tmp.unlink(missing_ok=True)
        raise


def append_log(path: Path, text: str) -> bool:
    """Appends a time-stamped entry to a job log. A log that cannot be written (a full disk) gets
    its entry printed on the terminal instead; returns whether the log took it."""
    entry = f"--- {time.strftime('%Y-%m-%d %H:%M:%S')} pid {os.getpid()}\n{text.rstrip()}\n"
    try:
        with open(path, "a") as f:
            f.write(entry)
        return True
    except OSError as e:
        print(f"mjx-infant: cannot write {path} ({e.strerror or e}); its entry, without tracebacks:\n"
              + _condensed(entry), file=sys.stderr)
        return False


def _condensed(text: str, limit: int = 12) -> str:
    """A log entry's distinct message lines, without traceback frames: what the terminal can take."""
    seen: list[str] = []
    for line in text.splitlines():
        if line.startswith(("Traceback", "  ", "During handling", "The above exception")) or not line.strip():
            continue
        line = line if len(line) <= 300 else line[:300] + "..."
        if line not in seen:
            seen.append(line)
    more = len(seen) - limit
    return "\n".join(seen[:limit] + ([f"... and {more} more lines"] if more > 0 else []))


@dataclass(frozen=True)
class RunFolder:
    path: Path

    def __post_init__(self):
        object.__setattr__(self, "path", Path(self.path))

    config_file = property(lambda self: self.path / "config.yaml")
    metrics_file = property(lambda self: self.path / "metrics.jsonl")
    summary_file = property(lambda self: self.path / "summary.json")
    best_params_file = property(lambda self: self.path / "best_params.json")
    chains_best_file = property(lambda self: self.path / "chains_best.npz")
    checkpoints = property(lambda self: self.path / "checkpoints")
    broken_checkpoints = property(lambda self: self.path / "checkpoints-broken")
    figures = property(lambda self: self.path / "figures")
    report_file = property(lambda self: self.path / "report.md")
    gait_metrics_file = property(lambda self: self.path / "gait_metrics.json")
    log_file = property(lambda self: self.path / "job.log")
    fingerprint_file = property(lambda self: self.path / "fingerprint.json")
    lock_file = property(lambda self: self.path / LOCK)

    def prepare(self, cfg: experiment.Config) -> None:
        """Creates (or clears) the folder and writes the resolved `config.yaml` (after `check_new`)."""
        if self.path.exists():
            for f in (self.metrics_file, self.summary_file, self.best_params_file, self.chains_best_file,
                      self.config_file, self.log_file, self.fingerprint_file):
                f.unlink(missing_ok=True)
            shutil.rmtree(self.checkpoints, ignore_errors=True)
        self.path.mkdir(parents=True, exist_ok=True)
        self.config_file.write_text(yaml.safe_dump(config.to_dict(cfg), sort_keys=False))
        self.record_fingerprint(fingerprint.make(cfg))

    def load_config(self) -> experiment.Config:
        if not self.config_file.is_file():
            raise ConfigError(f"{self.path} is not a run folder (no {self.config_file.name})")
        cfg = experiment.load(self.config_file)
        experiment.check(cfg, str(self.config_file))
        return cfg

    def metrics(self) -> list[dict]:
        return read_jsonl(self.metrics_file) if self.metrics_file.is_file() else []

    def summary(self) -> dict:
        """The run's summary.json; {} when there is none, and when it is damaged (with a warning:
        the job rewrites it at its next checkpoint, from the checkpoint and metrics.jsonl)."""
        if not self.summary_file.is_file():
            return {}
        try:
            out = json.loads(self.summary_file.read_text())
        except (ValueError, UnicodeDecodeError) as e:
            warnings.warn(f"{self.summary_file} is damaged ({e}); reading the run as not yet summarised", stacklevel=2)
            return {}
        return out if isinstance(out, dict) else {}

    def checkpoint_steps(self) -> list[int]:
        """The committed checkpoint steps on disk (orbax names a step's folder by its number while
        it is being written it carries a suffix)."""
        if not self.checkpoints.is_dir():
            return []
        return sorted(int(p.name) for p in self.checkpoints.iterdir() if p.name.isdigit())

    def finished(self) -> bool:
        return self.summary().get("finished", False)

    def failed(self) -> bool:
        return self.summary().get("status") == "failed"

    def metrics_prefix(self) -> tuple[list[str], str | None]:
        """(the lines of the run's consecutive rows from iteration 0, why the file has no more of
        them: None when every line is such a row). A torn last line is the normal end of a kill."""
        if not self.metrics_file.exists():
            return [], f"{self.metrics_file} is missing"
        keep = []
        for number, line, row, torn in _json_lines(self.metrics_file):
            if not isinstance(row, dict) or "iteration" not in row:
                # a torn last line is the normal end of a kill: the replay writes it again
                return keep, None if torn else f"line {number} of {self.metrics_file} is damaged"
            if row["iteration"] != len(keep):
                return keep, f"line {number} of {self.metrics_file} holds iteration {row['iteration']}, not {len(keep)}"
            keep.append(line)
        return keep, None

    def record_fingerprint(self, fp: dict) -> None:
        _write_atomic(self.fingerprint_file, json.dumps(fp, indent=2) + "\n")

    def keep_metrics(self, lines: list[str]) -> None:
        _write_atomic(self.metrics_file, "".join(line + "\n" for line in lines))

    def write_results(self, summary: dict, best_params: dict) -> None:
        _write_atomic(self.best_params_file, json.dumps(best_params, indent=2) + "\n")
        _write_atomic(self.summary_file, json.dumps(summary, indent=2) + "\n")

    def write_chains_best(self, best_x, best_u) -> None:
        """Each chain's best point (unit coordinates, (P, n)) and its stored U (P,)."""
        tmp = self.chains_best_file.with_suffix(".tmp.npz")
        np.savez(tmp, best_x=np.asarray(best_x), best_U=np.asarray(best_u))
        os.replace(tmp, self.chains_best_file)

    def chains_best(self) -> tuple[np.ndarray, np.ndarray]:
        with np.load(self.chains_best_file) as z:
            return z["best_x"], z["best_U"]

    def log(self, text: str) -> None:
        append_log(self.log_file, text)


@dataclass(frozen=True)
class SweepFolder:
    path: Path

    def __post_init__(self):
        object.__setattr__(self, "path", Path(self.path))

    spec_file = property(lambda self: self.path / "sweep.yaml")
    index_file = property(lambda self: self.path / "sweep.json")
    points = property(lambda self: self.path / "points")
    summary_file = property(lambda self: self.path / "summary.csv")
    comparison_figure = property(lambda self: self.path / "comparison.png")
    lock_file = property(lambda self: self.path / LOCK)

    def point(self, name: str) -> RunFolder:
        return RunFolder(self.points / name)

    def index(self) -> dict:
        return json.loads(self.index_file.read_text())

    def run_folder(self, entry: dict) -> RunFolder:
        """The run folder of one point of the index."""
        return RunFolder(self.path / entry["run_dir"])

    def relative(self, name: str) -> str:
        return str(self.point(name).path.relative_to(self.path))


@dataclass(frozen=True)
class SimFolder:
    """What `mjx-infant simulate` writes: one rollout's terms, parameters, config and traces."""

    path: Path

    def __post_init__(self):
        object.__setattr__(self, "path", Path(self.path))

    terms_file = property(lambda self: self.path / "terms.json")
    params_file = property(lambda self: self.path / "params.json")
    config_file = property(lambda self: self.path / "config.yaml")
    traces_file = property(lambda self: self.path / "traces.npz")

    def write(self, cfg: experiment.Config, terms: dict, params: dict, traces: dict) -> list[str]:
        """Writes the four files; returns their names."""
        self.path.mkdir(parents=True, exist_ok=True)
        self.terms_file.write_text(json.dumps(terms, indent=2) + "\n")
        self.params_file.write_text(json.dumps(params, indent=2) + "\n")
        self.config_file.write_text(yaml.safe_dump(config.to_dict(cfg), sort_keys=False))
        np.savez_compressed(self.traces_file, **traces)
        return [f.name for f in (self.terms_file, self.params_file, self.config_file, self.traces_file)]


def is_sweep(path) -> bool:
    return SweepFolder(path).index_file.is_file()


def check_new(folder: Path, overwrite: bool, what: str) -> None:
    """An existing folder is never started again without `overwrite` (checked on every process
    before any writes one). The job's own lock does not count."""
    folder = Path(folder)
    exists = folder.exists() and any(p.name != LOCK for p in folder.iterdir())
    processes.barrier(f"checked {folder}")
    if exists and not overwrite:
        raise UsageError(f"{what} folder {folder} already exists; use `mjx-infant resume {folder}` to continue "
                         "it, or pass --overwrite to start it again from scratch")
