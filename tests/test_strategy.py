"""The strategy interface (`optim.strategy`): every mode in the registry implements it, and each
mode's own check names the config key it refuses."""
import dataclasses
import inspect

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_infant import experiment
from mjx_infant.errors import ConfigError
from mjx_infant.optim import development
from mjx_infant.optim.development import AnnealConfig
from mjx_infant.optim.modes import MODES
from mjx_infant.optim.strategy import Found, State, Step, Strategy

P = 8


@pytest.mark.parametrize("mode", list(MODES))
def test_every_mode_implements_the_strategy(mode):
    cls = MODES[mode]
    if not cls.has_current:  # the evolution strategies
        pytest.importorskip("evosax")
    assert issubclass(cls, Strategy) and not inspect.isabstract(cls) and mode in cls.modes
    cfg = experiment.load(None, [f"anneal.mode={mode}", f"anneal.population={P}"])
    sp = experiment.space(cfg)
    strategy = cls.build(cfg.anneal, sp)
    assert hash(strategy) == hash(cls.build(cfg.anneal, sp))  # static: it jits as a static argument
    params = development.sa_params(cfg.anneal, sp)
    n = sp.size
    x0 = jnp.full((P, n) if cls.has_current else (n,), 0.5)
    mask = (jnp.arange(n) % 2).astype(jnp.float32)

    @jax.jit
    def iteration(key):
        state = strategy.init(key, x0, 1.0, params, aux0={"t": jnp.zeros(P)})
        state = strategy.recost(state, state.f, state.best_f, restart=True)
        at = Step(mask=mask, restart=True)
        state, x = strategy.ask(state, params, at)
        f = jnp.sum((x - 0.3) ** 2, -1)
        state = strategy.tell(state, x, Found(f, aux={"t": f}), params, at)
        return state, x, strategy.best(state), strategy.metrics(state, params, {"odd": np.asarray(mask) > 0})

    state, x, (best_x, best_f), metrics = iteration(jax.random.key(0))
    assert x.shape == (P, n) and bool(jnp.all((x >= 0) & (x <= 1)))
    assert bool(jnp.all(x[:, np.asarray(mask) == 0] == 0.5))  # the frozen coordinates do not move
    assert all(hasattr(state, name) for name in State.__annotations__) and int(state.iteration) == 1
    for name in strategy.per_member:  # one entry per member: what the devices split
        assert all(leaf.shape[0] == P for leaf in jax.tree.leaves(getattr(state, name))), name
    assert float(best_f) == float(jnp.min(state.best_f)) and best_x.shape == (n,)
    assert {"temperature", "sigma", "acceptance"} <= set(metrics)
    assert all(jnp.shape(v) == () for v in metrics.values())
    assert np.isfinite(float(metrics["sigma"]))


@pytest.mark.parametrize("mode,key,value,other", [
    ("walkers", "selection", 1.0, "chains"),
    ("tempering", "selection", 1.0, "chains"),
    ("tempering", "ladder_ratio", 1e6, "walkers"),
    ("chains", "sigma0", 0.5, "cma_es"),  # above sigma_max, whose bound an ES does not have
    ("open_es", "population", 3, "cma_es"),
    ("cma_es", "random_start", ("gamma",), "walkers"),
])
def test_a_modes_check_names_the_key_it_refuses(mode, key, value, other):
    bad = dataclasses.replace(AnnealConfig(), mode=mode, **{key: value})
    with pytest.raises(ConfigError, match=rf"anneal\.{key} "):
        MODES[mode].check(bad)
    text = list(value) if isinstance(value, tuple) else value
    with pytest.raises(ConfigError, match=rf"'anneal'.*anneal\.{key} "):  # through the config, as a user meets it
        experiment.load(None, [f"anneal.mode={mode}", f"anneal.{key}={text}"])
    MODES[other].check(dataclasses.replace(bad, mode=other))  # the rule is the mode's own
