import pytest

from mjx_infant import cli

cli.default_gl()  # as the command does, before anything imports mujoco: the tests render too

import mjx_infant  # noqa: E402


@pytest.fixture(scope="session")
def infant():
    """The default infant on MJX's JAX backend (the tests of MJX physics and of touch from its
    contact slots), built once per session (building compiles the model twice)."""
    return mjx_infant.build(mjx_infant.load(None, ["sim.impl=jax"]))


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    """A persistent compilation cache for a module's develop jobs."""
    return str(tmp_path_factory.mktemp("jax-cache"))
