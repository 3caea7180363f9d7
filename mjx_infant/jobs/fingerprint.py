"""What a run folder's results depend on, recorded when the run starts and checked on every resume:
the resolved config, the source of the modules that build its programs, and the versions of the
libraries that compile and simulate them. A resume under a changed config or code would mix two
runs in one folder; it is refused, naming what changed, unless the user accepts the changes, which
are then recorded in `job.log` and in the fingerprint's history. Keys that set shapes (outside
`experiment.NUMERIC`) cannot change under a saved state at all."""
from __future__ import annotations

import hashlib
import importlib.metadata
import json
import time
from pathlib import Path

from mjx_infant import config, experiment
from mjx_infant.errors import UsageError

_ROOT = Path(__file__).resolve().parents[1]
# the modules whose code decides what a run computes (jobs/ and analysis/ only drive and read it)
_PROGRAM_SOURCES = ("model", "control", "optim", "config.py", "experiment.py")
_LIBRARIES = ("jax", "jaxlib", "mujoco", "mujoco-mjx", "numpy")


def code_digest() -> str:
    """sha256 over the program modules' source, in a fixed order."""
    h = hashlib.sha256()
    for name in _PROGRAM_SOURCES:
        path = _ROOT / name
        for f in sorted(path.rglob("*.py")) if path.is_dir() else [path]:
            h.update(str(f.relative_to(_ROOT)).encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()


def _versions() -> dict[str, str]:
    out = {}
    for lib in _LIBRARIES:
        try:
            out[lib] = importlib.metadata.version(lib)
        except importlib.metadata.PackageNotFoundError:
            out[lib] = "absent"
    return out


def make(cfg: experiment.Config) -> dict:
    return {"config": config.to_dict(cfg), "code_sha256": code_digest(), "versions": _versions(), "history": []}


def _flat(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        if isinstance(v, dict):
            out.update(_flat(v, f"{prefix}{k}."))
        else:
            out[f"{prefix}{k}"] = v
    return out


def changes(recorded: dict, now: dict) -> list[str]:
    """What differs between two fingerprints, one readable entry per key, version or the code."""
    old, new = _flat(recorded.get("config", {})), _flat(now["config"])
    out = [f"{k}: {json.dumps(old.get(k, '(absent)'))} -> {json.dumps(new.get(k, '(absent)'))}"
           for k in sorted(set(old) | set(new)) if old.get(k, "(absent)") != new.get(k, "(absent)")]
    for lib, v in now["versions"].items():
        was = recorded.get("versions", {}).get(lib)
        if was != v:
            out.append(f"{lib} {was} -> {v}")
    if recorded.get("code_sha256") != now["code_sha256"]:
        out.append("the source of mjx_infant's model/control/optim modules (code_sha256)")
    return out


def _shape_keys(cfg_old: experiment.Config, cfg_new: experiment.Config, changed: list[str]) -> list[str]:
    """The changed keys that fix the program's shapes (none when the programs are the same)."""
    if experiment.static_signature(cfg_old) == experiment.static_signature(cfg_new):
        return []
    keys = [c.split(":")[0] for c in changed if ":" in c]
    fixed = [k for k in keys if not any(k == n or k.startswith(n + ".") for n in experiment.NUMERIC)]
    return fixed or ["the schedule's total length or the chains' start spread"]


def check(path: Path, cfg: experiment.Config, accept: bool, log) -> dict | None:
    """Compares the run's fingerprint file `path` with `cfg` and this code; returns the fingerprint
    the folder should record from now on, or None when it is unchanged. No file (a folder made
    before fingerprints): this one. A change is refused (UsageError), or with `accept` recorded
    through `log(text)` and in the new fingerprint's history."""
    now = make(cfg)
    if not path.is_file():
        print(f"mjx-infant: {path.parent} has no {path.name} (made by an older version); recording this config "
              "and code as the run's from now on")
        return now
    try:
        recorded = json.loads(path.read_text())
        recorded_cfg = config.from_dict(experiment.Config, recorded["config"])
    except (ValueError, KeyError, TypeError) as e:
        raise UsageError(f"{path} is damaged ({e}); it records what the run was started with, so the run cannot be "
                         "checked: restore the file, or start the run again with --overwrite") from None
    changed = changes({**recorded, "config": config.to_dict(recorded_cfg)}, now)  # under today's key names
    if not changed:
        return None
    listed = "; ".join(changed)
    shapes = _shape_keys(recorded_cfg, cfg, changed)
    if shapes:
        raise UsageError(f"{path.parent}: {', '.join(shapes)} changed since the run started ({listed}); these set "
                         "the shapes of the saved state, so the run cannot go on under them: restore config.yaml, "
                         "or start a new run")
    if not accept:
        raise UsageError(f"{path.parent} changed since the run started: {listed}. Resuming would mix two runs in one "
                         "folder: restore config.yaml (or the code), or pass --accept-changes to go on under the "
                         "changes from the last checkpoint (they are recorded in job.log)")
    log(f"resumed under changes accepted with --accept-changes: {listed}")
    now["history"] = [*recorded.get("history", []), {"when": time.strftime("%Y-%m-%d %H:%M:%S"), "changes": changed}]
    return now
