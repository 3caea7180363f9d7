import os

import pytest

from mjx_infant import cli

cli.default_gl()  # as the command does, before anything imports mujoco: the tests render too

import mjx_infant  # noqa: E402


@pytest.fixture(scope="session")
def infant():
    """The default infant on MJX's JAX backend (the tests of MJX physics and of touch from its
    contact slots), built once per session (building compiles the model twice)."""
    return mjx_infant.build(mjx_infant.load(None, ["sim.impl=jax"]))


@pytest.fixture(scope="session")
def cache(tmp_path_factory):
    """The session's persistent compilation cache for develop jobs, one folder for every test
    worker, so that a program of MJX's JAX backend that one test compiled serves the subprocesses
    of the others (its key is the program itself, so sharing cannot change a result)."""
    base = tmp_path_factory.getbasetemp()
    path = (base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base) / "jax-cache"
    path.mkdir(exist_ok=True)
    return str(path)


# The slowest files first: the test runner hands whole files to its workers in the order they were
# collected (--dist loadfile --no-loadscope-reorder; xdist's own order puts files with many tests
# first), so these would otherwise start last and run alone at the end.
SLOWEST = ("test_main_job.py", "test_develop.py", "test_faults.py", "test_rollout.py")


def pytest_collection_modifyitems(items):
    first = {name: i for i, name in enumerate(SLOWEST)}
    items.sort(key=lambda item: first.get(item.path.name, len(SLOWEST)))
