"""The package's shape: data flows one way through its layers, and importing it changes nothing
process-wide."""
import ast
import os
import subprocess
import sys
from pathlib import Path

PACKAGE = Path(__file__).parents[1] / "mjx_infant"
# Lowest first: a module may import only from its own layer or the ones before it.
LAYERS = ("errors", "config", "model", "control", "optim", "experiment", "jobs", "analysis", "cli")


def _imports(path: Path) -> set[str]:
    """The top-level names under mjx_infant that a module imports."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "mjx_infant":
            parts = node.module.split(".")
            out |= {n.name for n in node.names} if len(parts) == 1 else {parts[1]}
        elif isinstance(node, ast.Import):
            out |= {a.name.split(".")[1] for a in node.names if a.name.startswith("mjx_infant.")}
    return out


def test_no_module_imports_from_a_higher_layer():
    upward = []
    for path in PACKAGE.rglob("*.py"):
        layer = path.relative_to(PACKAGE).with_suffix("").parts[0]
        if layer == "__init__":
            continue
        assert layer in LAYERS, f"{path}: a module outside the layers {LAYERS}"
        upward += [f"{path.relative_to(PACKAGE)} imports {m}" for m in _imports(path)
                   if m in LAYERS and LAYERS.index(m) > LAYERS.index(layer)]
    assert not upward, upward


def _module_imports(path: Path) -> set[str]:
    """The package modules (dotted, e.g. 'model.engine') a module imports anywhere in its body,
    lazy imports included. `from mjx_infant.model import engine` names the module `model.engine`."""
    modules = {p.relative_to(PACKAGE).with_suffix("").as_posix().replace("/", ".") for p in PACKAGE.rglob("*.py")}
    out = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.module.split(".")[0] == "mjx_infant":
            base = node.module.partition(".")[2]
            for n in node.names:
                name = f"{base}.{n.name}" if base else n.name
                out.add(name if name in modules else base)
        elif isinstance(node, ast.Import):
            out |= {a.name.partition(".")[2] for a in node.names if a.name.startswith("mjx_infant.")}
    return {m for m in out if m in modules}


def test_no_import_cycle_between_modules():
    graph = {p.relative_to(PACKAGE).with_suffix("").as_posix().replace("/", "."): _module_imports(p)
             for p in PACKAGE.rglob("*.py") if p.name != "__init__.py"}
    done, cycles = set(), []

    def visit(m, path):
        if m in path:
            cycles.append(" -> ".join(path[path.index(m):] + [m]))
            return
        if m in done or m not in graph:
            return
        for n in sorted(graph[m]):
            visit(n, path + [m])
        done.add(m)

    for m in sorted(graph):
        visit(m, [])
    assert not cycles, cycles


def test_importing_the_package_changes_nothing_process_wide():
    # The third-party libraries first, so that what they do on import is not counted as ours.
    code = """
import io, logging, os, sys
import jax, mujoco, orbax.checkpoint, tqdm, matplotlib
env, out, err = dict(os.environ), sys.stdout, sys.stderr
levels = {n: logging.getLogger(n).level for n in ("", "absl", "jax")}
precision = jax.config.jax_default_matmul_precision
import mjx_infant, mjx_infant.experiment, mjx_infant.jobs.develop, mjx_infant.jobs.sweep
import mjx_infant.analysis.report, mjx_infant.analysis.render, mjx_infant.jobs.bench
assert dict(os.environ) == env, set(os.environ.items()) ^ set(env.items())
assert sys.stdout is out and sys.stderr is err
assert {n: logging.getLogger(n).level for n in levels} == levels
assert jax.config.jax_default_matmul_precision == precision
"""
    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    env["MUJOCO_GL"] = "disable"  # the check is about our modules; no GL is needed to import them
    proc = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]


def test_importing_the_package_alone_loads_neither_jax_nor_mujoco():
    # So the `mjx-infant` command can choose MUJOCO_GL before mujoco reads it.
    code = "import sys, mjx_infant, mjx_infant.cli; assert not {'jax', 'mujoco'} & set(sys.modules), 'loaded'"
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
