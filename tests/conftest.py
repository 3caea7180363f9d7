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
