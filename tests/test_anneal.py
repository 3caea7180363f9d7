"""The simulated-annealing core (`anneal`) and its modes (`walkers`, `chains`, `tempering`): optimisation,
Metropolis statistics, reflection, modes, recost."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_infant.optim.anneal import Annealer, SAParams, SAState, reflect
from mjx_infant.optim.chains import Chains
from mjx_infant.optim.strategy import Found, Step, best_index
from mjx_infant.optim.tempering import Tempering
from mjx_infant.optim.walkers import Walkers

# the strategy object is static (hashable), so the unbound methods (every mode's) jit with it as a static argument
init = jax.jit(Annealer.init, static_argnums=0)
ask = jax.jit(Annealer.ask, static_argnums=0)
tell = jax.jit(Annealer.tell, static_argnums=0)
recost = jax.jit(Annealer.recost, static_argnums=0)


def params_for(annealer, **kw):
    return annealer.default_params()._replace(**{k: jnp.asarray(v) for k, v in kw.items()})


def make_run(annealer, params, cost, iters, mask_fn=None):
    """jit(key, x0 -> final state) of `iters` ask/cost/tell steps under lax.scan."""
    def step(state, _):
        mask = None if mask_fn is None else mask_fn(state.iteration)
        state, x_new = ask(annealer, state, params, Step(mask=mask))
        return tell(annealer, state, x_new, cost(x_new), params), None

    @jax.jit
    def run(key, x0):
        x0 = jnp.broadcast_to(x0, (annealer.pop_size, annealer.num_dims))
        state = init(annealer, key, x0, cost(x0), params)
        return jax.lax.scan(step, state, None, length=iters)[0]
    return run


# --- 1, 2: optimisation ---------------------------------------------------------------------------

def sphere36(x):
    """The 36-D sphere of docs/benchmarks.md (optimum off the centre; start value 41.5)."""
    return 100.0 * jnp.sum((x - 0.5 - 0.15 * jnp.sin(1.0 + jnp.arange(36))) ** 2, -1)


def test_shifted_quadratic_reaches_optimum():
    c = jnp.array([0.2, 0.7, 0.4, 0.9])
    annealer = Walkers(pop_size=16, num_dims=4)
    params = params_for(annealer, t0=0.01, cooling=0.995)  # T ends at 0.01 * 0.995**1500 = 5e-6
    state = make_run(annealer, params, lambda x: jnp.sum((x - c) ** 2, -1), 1500)(
        jax.random.key(0), jnp.full(4, 0.5))
    best_x, best_f = Annealer.best(state)
    # Tolerance 1e-2 (Euclidean), 55x closer than the start (|0.5 - c| = 0.55): at the final
    # temperature one chain's Boltzmann spread is sqrt(n T / 2) ~ 3e-3, and the best of 16 chains
    # over the run is closer still (about 6e-4 over seeds 0-4), so 1e-2 leaves a wide margin while
    # still failing any run that has not converged.
    assert float(jnp.linalg.norm(best_x - c)) < 1e-2
    assert float(best_f) == pytest.approx(float(jnp.sum((best_x - c) ** 2)), rel=1e-5)
    assert np.all(np.asarray(state.best_f) <= np.asarray(state.f))


X_STAR = 0.5 + jnp.array([0.03, -0.05, 0.07, -0.02, 0.04])


def rastrigin(x):
    """5-D Rastrigin on [0, 1]^5, global minimum 0 at the interior point X_STAR."""
    z = 10.24 * (x - X_STAR)
    return 10.0 * z.shape[-1] + jnp.sum(z ** 2 - 10.0 * jnp.cos(2 * jnp.pi * z), -1)


def test_rastrigin_finds_global_basin():
    annealer = Walkers(pop_size=64, num_dims=5)
    iters, t_end = 3000, 1e-3
    params = params_for(annealer, t0=10.0, cooling=(t_end / 10.0) ** (1 / iters), target_accept=0.1)
    # One coordinate per iteration (the mask cycles through them). With isotropic 5-D steps and
    # these settings the best of 64 chains reached the global basin in 1 of 12 seeds; with
    # coordinate moves, 53-60 of the 64 chains end there in each of 12 seeds (best <= 3e-4), so
    # requiring it of all three runs below is robust.
    run = make_run(annealer, params, rastrigin, iters,
                   mask_fn=lambda it: jax.nn.one_hot(it % 5, 5))
    keys = jax.random.split(jax.random.key(1), 3)
    x0 = jax.random.uniform(jax.random.key(2), (3, 64, 5))
    best_f = jax.vmap(run)(keys, x0).best_f.min(axis=1)  # three independent runs
    # The nearest local minima (one coordinate at z = +-1) cost about 0.995, so a best below 0.5
    # can only lie in the global basin.
    assert np.all(np.asarray(best_f) < 0.5), best_f


# --- 3: Metropolis statistics ------------------------------------------------------------------

@pytest.mark.parametrize("delta,temperature", [(1.0, 1.0), (0.5, 0.25)])
def test_metropolis_acceptance_frequency(delta, temperature):
    P, rounds = 20000, 5
    annealer = Chains(pop_size=P, num_dims=1)
    params = params_for(annealer, t0=temperature, cooling=1.0, adapt_rate=0.0)
    state = init(annealer, jax.random.key(3), jnp.full(1, 0.5), jnp.zeros(P), params)
    count = 0
    for _ in range(rounds):
        state, x_new = ask(annealer, state, params)
        state = tell(annealer, state, x_new, state.f + delta, params)  # every proposal is worse by exactly delta
        count += int(state.accepted.sum())
    n = P * rounds
    p = np.exp(-delta / temperature)
    assert abs(count / n - p) < 4 * np.sqrt(p * (1 - p) / n), (count / n, p)
    assert np.all(np.asarray(state.temperature) == np.float32(temperature))  # cooling 1
    assert np.all(np.asarray(state.sigma) == np.float32(params.sigma0))  # adapt_rate 0


def test_metropolis_edge_cases():
    P = 6
    annealer = Chains(pop_size=P, num_dims=2)
    params = params_for(annealer, t0=1e-3)
    f0 = jnp.array([0.0, 0.0, 0.0, 0.0, jnp.inf, jnp.nan])
    state = init(annealer, jax.random.key(4), jnp.full(2, 0.5), f0, params)
    state, x_new = ask(annealer, state, params)
    f_new = jnp.array([-1.0, jnp.nan, jnp.inf, -jnp.inf, 7.0, 8.0])
    state = tell(annealer, state, x_new, f_new, params)
    # improvements always; non-finite never; a finite cost always replaces a non-finite one
    np.testing.assert_array_equal(np.asarray(state.accepted), [True, False, False, False, True, True])
    np.testing.assert_array_equal(np.asarray(state.f), [-1.0, 0.0, 0.0, 0.0, 7.0, 8.0])
    np.testing.assert_array_equal(np.asarray(state.best_f), [-1.0, 0.0, 0.0, 0.0, 7.0, 8.0])
    np.testing.assert_array_equal(np.asarray(state.best_x[0]), np.asarray(x_new[0]))


# --- 4: reflection -------------------------------------------------------------------------------

def test_reflect_folds_like_a_triangle_wave():
    y = jnp.array([-0.2, 1.3, 2.4, -1.7, 7.25, -7.25, 0.0, 1.0, 0.37])
    np.testing.assert_allclose(np.asarray(jax.jit(reflect)(y)), [0.2, 0.7, 0.4, 0.3, 0.75, 0.75, 0.0, 1.0, 0.37],
                               atol=1e-6)
    inside = jax.random.uniform(jax.random.key(5), (1000,))
    np.testing.assert_array_equal(np.asarray(jax.jit(reflect)(inside)), np.asarray(inside))  # exact in the box


def test_proposals_in_box_masked_exact_and_symmetric():
    P = 20000
    # huge steps from the faces and corners: everything folds back into [0, 1]
    annealer = Walkers(pop_size=P, num_dims=4)
    params = params_for(annealer, sigma0=3.0)
    x0 = jnp.tile(jnp.array([[0.0, 1.0, 1e-7, 0.999], [0.3, 0.6, 0.01, 0.5]]), (P // 2, 1))
    x0 = x0 + jax.random.uniform(jax.random.key(6), x0.shape) * 1e-3 * jnp.array([0, 0, 1, 1])
    state = init(annealer, jax.random.key(7), x0, jnp.zeros(P), params)
    mask = jnp.array([1, 0, 1, 0])
    state2, prop = jax.jit(annealer.ask)(state, params, Step(mask=mask))
    prop = np.asarray(prop)
    assert prop.min() >= 0.0 and prop.max() <= 1.0
    np.testing.assert_array_equal(prop[:, [1, 3]], np.asarray(x0)[:, [1, 3]])  # frozen: bit-identical
    assert np.mean(prop[:, [0, 2]] != np.asarray(x0)[:, [0, 2]]) > 0.99  # free entries move
    assert not np.array_equal(np.asarray(jax.random.key_data(state2.key)),
                              np.asarray(jax.random.key_data(state.key)))  # the key was split

    # from the centre the reflected Gaussian is symmetric: mean step 0, for small and large sigma
    for sigma in (0.01, 0.4):
        p = params_for(annealer, sigma0=sigma)
        _, y = ask(annealer, init(annealer, jax.random.key(8), jnp.full(4, 0.5), jnp.zeros(P), p), p)
        step = np.asarray(y) - 0.5
        assert abs(step.mean()) < 4 * step.std() / np.sqrt(step.size), (sigma, step.mean())
        if sigma == 0.01:  # no folding happens: plain N(0, sigma)
            assert step.std() == pytest.approx(sigma, rel=0.03)

    # at a face: reflection, not clipping; no mass on the face, mean |N(0, sigma)| = sigma sqrt(2/pi)
    p = params_for(annealer, sigma0=0.05)
    _, y = ask(annealer, init(annealer, jax.random.key(9), jnp.zeros(4), jnp.zeros(P), p), p)
    y = np.asarray(y)
    assert np.mean(y == 0.0) < 1e-3
    assert y.mean() == pytest.approx(0.05 * np.sqrt(2 / np.pi), rel=0.03)


# --- 5: modes ------------------------------------------------------------------------------------

def _random_tells(annealer, params, n=6, restart_at=-1):
    key = jax.random.key(10)
    state = init(annealer, key, jnp.full(3, 0.5), jnp.zeros(annealer.pop_size), params)
    for k in range(n):
        state, x_new = ask(annealer, state, params)
        f_new = jax.random.normal(jax.random.fold_in(key, k), (annealer.pop_size,))
        state = tell(annealer, state, x_new, f_new, params, Step(restart=k == restart_at))
    return state


def _restart(annealer, params, f_new, df=None, temperature=None, cool=False):
    """One tell with restart=True from a population whose current costs are all 0."""
    P = annealer.pop_size
    state = init(annealer, jax.random.key(3), jnp.full(annealer.num_dims, 0.5), jnp.zeros(P), params)
    if temperature is not None:
        state = state._replace(temperature=jnp.full(P, temperature, jnp.float32))
    state, x_new = ask(annealer, state, params, Step(restart=True))
    return tell(annealer, state, x_new, Found(jnp.asarray(f_new, jnp.float32),
                                              df=None if df is None else jnp.asarray(df, jnp.float32)),
                params, Step(restart=True, cool=cool))


@pytest.mark.parametrize("mode", [Chains, Walkers])
def test_restart_sets_an_absolute_stage_temperature(mode):
    """A stage's T accepts its median uphill move with probability stage_accept, whatever T was
    before (no compounding), with the step size back at sigma0. The uphill moves are the
    caller's `df` (the develop program's: U without the fall penalty), by default f' - f."""
    annealer = mode(pop_size=8, num_dims=2)
    params = params_for(annealer, t0=123.0, cooling=0.5, stage_accept=0.5, sigma0=0.07, adapt_rate=0.0)
    f_new = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, -1.0, 9.0]  # the 9.0 fell: a penalty of 5 over a relief of 0.05
    df = [0.1, 0.2, 0.3, 0.4, 0.5, 0.6, -1.0, 0.05]
    expected = 0.3 / np.log(2.0)  # the median of 0.05, 0.1, ..., 0.6
    for before in (None, 1e-4, 50.0):
        out = _restart(annealer, params, f_new, df, before)
        np.testing.assert_allclose(np.asarray(out.temperature), expected, rtol=1e-5)
        np.testing.assert_allclose(np.asarray(out.sigma), 0.07, rtol=1e-6)
    # the Metropolis test of that iteration runs at the new T: the improvement is accepted, the fall
    # (9.0 at T 0.43) almost never
    assert bool(out.accepted[6])
    np.testing.assert_allclose(np.asarray(_restart(annealer, params, f_new, df, cool=True).temperature),
                               expected * 0.5, rtol=1e-5)
    # without df, the cost differences themselves: the median of 0.1, ..., 0.6 and 9.0
    np.testing.assert_allclose(np.asarray(_restart(annealer, params, f_new).temperature), 0.4 / np.log(2.0),
                               rtol=1e-5)
    # another acceptance probability: T = median / ln(1 / p)
    p = params._replace(stage_accept=jnp.float32(0.1))
    np.testing.assert_allclose(np.asarray(_restart(annealer, p, f_new, df).temperature), 0.3 / np.log(10.0),
                               rtol=1e-5)
    # no uphill move: T stays where it was
    np.testing.assert_allclose(np.asarray(_restart(annealer, params, f_new, -np.ones(8), 2.0).temperature), 2.0,
                               rtol=1e-6)


def test_chains_cool_geometrically_to_the_floor():
    annealer = Chains(pop_size=8, num_dims=3)
    state = _random_tells(annealer, params_for(annealer, t0=2.0, cooling=0.9, adapt_rate=0.2))
    np.testing.assert_allclose(np.asarray(state.temperature), 2.0 * 0.9 ** 6, rtol=1e-5)
    state = _random_tells(annealer, params_for(annealer, t0=1.0, cooling=0.1, t_min=0.05), n=4)
    np.testing.assert_allclose(np.asarray(state.temperature), 0.05, rtol=1e-6)


def test_walkers_resample_by_the_temperature_step():
    """Population annealing: when T falls from T0 to T1 the walkers are resampled with weights
    exp(-(1/T1 - 1/T0)(f - min f)) (systematic: each state gets floor or ceil of P w copies); a
    step that holds T moves no one."""
    P, T0, cooling = 400, 0.5, 0.5
    f0 = np.asarray(jax.random.uniform(jax.random.key(5), (P,), maxval=2.0), np.float64)
    annealer = Walkers(pop_size=P, num_dims=1)
    params = params_for(annealer, t0=T0, cooling=cooling, adapt_rate=0.2)
    x0 = jnp.linspace(0.0, 1.0, P)[:, None]
    state = init(annealer, jax.random.key(3), x0, jnp.asarray(f0, jnp.float32), params, aux0={"source": jnp.arange(P)})
    state, x_new = ask(annealer, state, params)
    never = jnp.full(P, jnp.inf)  # no proposal is accepted: only the resampling moves states
    out = tell(annealer, state, x_new, Found(never, aux={"source": jnp.full(P, -1)}), params)
    np.testing.assert_allclose(np.asarray(out.temperature), T0 * cooling, rtol=1e-6)
    w = np.exp(-(1.0 / (T0 * cooling) - 1.0 / T0) * (f0 - f0.min()))
    copies = np.bincount(np.asarray(out.aux["source"]), minlength=P)
    expected = P * w / w.sum()
    assert np.all((copies >= np.floor(expected) - 1e-3) & (copies <= np.ceil(expected) + 1e-3))
    assert (copies == 0).sum() > P // 10  # it does select
    np.testing.assert_array_equal(np.asarray(out.f), f0.astype(np.float32)[np.asarray(out.aux["source"])])
    np.testing.assert_array_equal(np.asarray(out.best_f), f0.astype(np.float32))  # each keeps its own best
    held = tell(annealer, state, x_new, Found(never, aux={"source": jnp.full(P, -1)}), params, Step(cool=False))
    np.testing.assert_array_equal(np.asarray(held.aux["source"]), np.arange(P))
    np.testing.assert_allclose(np.asarray(held.temperature), T0, rtol=1e-6)


def test_the_ess_rule_cools_at_most_by_cool_limit_where_ties_hold_its_share():
    """15 of 16 walkers tied at the lowest cost (copies whose proposals were all rejected) keep
    15/16 of the effective sample size at any cooling, above the 0.9 asked: the rule alone drops T
    to the floor (t_min) in one step, which ends the resampling; `cool_limit` 0.5 halves it."""
    annealer = Walkers(pop_size=16, num_dims=2)
    f0 = jnp.asarray([0.0] * 15 + [1.0], jnp.float32)
    never = Found(jnp.full(16, jnp.inf))  # no proposal accepted: the temperature step alone
    temperatures = {}
    for limit in (0.0, 0.5):
        params = params_for(annealer, t0=1.0, cooling=0.99, ess=0.9, cool_limit=limit, t_min=1e-5)
        state = init(annealer, jax.random.key(0), jnp.full(2, 0.5), f0, params)
        state, x_new = ask(annealer, state, params)
        temperatures[limit] = float(tell(annealer, state, x_new, never, params).temperature[0])
    assert temperatures[0.0] == pytest.approx(1e-5)
    assert temperatures[0.5] == pytest.approx(0.5)


def _sphere_evaluations_to_one_percent(ess, seed):
    """The evaluations the 36-D sphere's best needs to reach 1 % of its start: 16 walkers, one
    stage as the develop program runs its last (no floor but t_min, the default cool_limit) with
    the ESS share `ess` and the geometric factor of a 700-iteration stage cooling to 1e-4, for
    its first 100 iterations (inf: not reached by then)."""
    from mjx_infant.optim.development import AnnealConfig, sa_params
    cost = sphere36
    annealer = Walkers(pop_size=16, num_dims=36)
    params = sa_params(AnnealConfig(sigma0=0.08))._replace(cooling=jnp.float32(1e-4 ** (1 / 700)),
                                                           ess=jnp.float32(ess))

    def step(state, it):
        at = Step(restart=it == 0)
        state, x = annealer.ask(state, params, at)
        state = annealer.tell(state, x, cost(x), params, at)
        return state, jnp.min(state.best_f)

    x0 = jnp.full((16, 36), 0.5)
    best = jax.jit(lambda k: jax.lax.scan(step, annealer.init(k, x0, cost(x0), params), jnp.arange(100))[1])(
        jax.random.key(seed))
    hit = np.flatnonzero(np.asarray(best) <= 0.01 * float(cost(x0[0])))
    return 16 * (int(hit[0]) + 1) if hit.size else np.inf


def test_the_last_stage_converges_at_its_ess_share():
    """The last stage's default ESS share (`anneal.final_ess`, 0.2) selects hard enough at each
    temperature step that the walkers reach 1 % of the sphere's start within 1,400 evaluations
    (about 1,072, 1.1 x CMA-ES's 976: docs/benchmarks.md), so that with the develop program's
    pairing and race (2.5 x at P = 16) it stays within 3 x CMA-ES; at the developmental stages'
    0.9 they have not by 1,600 (1,776-2,080 on these seeds)."""
    from mjx_infant.optim.development import AnnealConfig
    for seed in range(3):
        assert _sphere_evaluations_to_one_percent(AnnealConfig().final_ess, seed) <= 1400, seed
        assert _sphere_evaluations_to_one_percent(AnnealConfig().ess, seed) == np.inf, seed


@pytest.mark.parametrize("mode", [Walkers, Chains])
def test_a_stage_temperature_is_set_by_the_landscape_not_the_noise(mode):
    """The failure this schedule replaces: population annealing that chose its steps by the ESS
    of the incremental weights cooled to the level of the rollout noise (SD 0.005) within 10-17
    iterations at any population size. Here a stage on a cost whose moves differ by O(0.1)
    starts at a T of that order at every population size, and ends, after 30 iterations with
    paired noise, at exactly stage_cooling times it: far above the noise."""
    noise, n, iters, stage_cooling = 0.005, 6, 30, 0.1
    c = 0.5 + 0.2 * jnp.sin(jnp.arange(n))

    def cost(x, key):
        return 5.0 * jnp.sum((x - c) ** 2, -1) + noise * jax.random.normal(key, x.shape[:-1])

    starts = []
    for P in (8, 64, 512):
        annealer = mode(pop_size=P, num_dims=n)
        params = params_for(annealer, t0=1.0, cooling=stage_cooling ** (1 / iters), sigma0=0.08, adapt_rate=0.3,
                            sigma_min=0.005, sigma_max=0.3, t_min=1e-6)

        def step(state, k):
            restart = state.iteration == 0
            state, x_new = annealer.ask(state, params, Step(restart=restart))
            key = jax.random.fold_in(jax.random.key(0), k)
            state = annealer.recost(state, cost(state.x, key), state.best_f)  # common random numbers
            state = annealer.tell(state, x_new, cost(x_new, key), params, Step(restart=restart))
            return state, state.temperature[0]

        @jax.jit
        def run(x0):
            state = annealer.init(jax.random.key(P), x0, cost(x0, jax.random.key(99)), params)
            return jax.lax.scan(step, state, jnp.arange(iters))[1]

        temps = np.asarray(run(jnp.full((P, n), 0.5)))
        t_start = temps[0] / params.cooling  # the first tell restarts, then cools once
        np.testing.assert_allclose(temps[-1], float(t_start) * stage_cooling, rtol=1e-4)
        assert temps[-1] > 5 * noise, (P, temps)
        starts.append(float(t_start))
    assert max(starts) < 2 * min(starts), starts  # the landscape's scale, not the population's size


def test_circular_coordinates_wrap_and_gait_moves_shift_half_a_cycle():
    P = 20000
    annealer = Walkers(pop_size=P, num_dims=3, circular=(0, 1), jumps=((0, 1),))
    params = params_for(annealer, sigma0=0.05)
    x0 = jnp.array([0.98, 0.02, 0.98])
    state = init(annealer, jax.random.key(6), x0, jnp.zeros(P), params)
    _, y = ask(annealer, state, params)
    y = np.asarray(y)
    assert y.min() >= 0.0 and y[:, :2].max() < 1.0
    for d in (0, 1):  # wrapped: the step is a plain N(0, sigma) across the seam
        step = np.mod(y[:, d] - float(x0[d]) + 0.5, 1.0) - 0.5
        assert abs(step.mean()) < 4 * 0.05 / np.sqrt(P)
        assert step.std() == pytest.approx(0.05, rel=0.03)
    assert np.mean(y[:, 0] < 0.5) == pytest.approx(0.345, abs=0.02)  # P(step > 0.02) of N(0, 0.05): across the seam
    assert y[:, 2].max() <= 1.0 and np.all(y[:, 2] > 0.5)  # reflected at the face, never wrapped to 0
    # every proposal a gait move: exactly half a cycle on the move's coordinates, the rest untouched
    p = params_for(annealer, sigma0=0.05, jump=1.0)
    _, y = ask(annealer, state, p)
    np.testing.assert_allclose(np.asarray(y[:, :2]), np.broadcast_to([0.48, 0.52], (P, 2)), atol=1e-6)
    np.testing.assert_array_equal(np.asarray(y[:, 2]), np.float32(0.98))
    _, back = ask(annealer, state._replace(x=y), p)
    np.testing.assert_allclose(np.asarray(back), np.broadcast_to(x0, (P, 3)), atol=1e-6)  # its own inverse
    # a move whose coordinates the mask freezes is not made
    _, y = ask(annealer, state, p, Step(mask=jnp.array([1, 0, 1])))
    np.testing.assert_array_equal(np.asarray(y[:, 1]), np.float32(0.02))
    assert np.mean(np.abs(np.asarray(y[:, 0]) - 0.48) < 1e-6) == 0.0
    # about `jump` of the proposals jump
    p = params_for(annealer, sigma0=1e-4, jump=0.2)
    _, y = ask(annealer, state, p)
    assert np.mean(np.abs(np.asarray(y[:, 0]) - 0.48) < 1e-3) == pytest.approx(0.2, abs=0.015)


def test_step_size_shrinks_while_steps_from_standing_points_fall():
    """s = acceptance - target, or -f / max_fall where the share f of the standing points' steps
    that fell exceeds max_fall: a population whose steps are all accepted but mostly fall shrinks
    its step in proportion to the falls; falls from points that had fallen already do not count."""
    P, rate = 10, 0.5
    annealer = Walkers(pop_size=P, num_dims=2)
    params = params_for(annealer, sigma0=0.1, adapt_rate=rate, target_accept=0.3, max_fall=0.3, sigma_max=1.0)
    state = init(annealer, jax.random.key(1), jnp.full(2, 0.5), jnp.full(P, 10.0), params)
    state, x_new = ask(annealer, state, params)
    better = jnp.zeros(P)  # every proposal is accepted

    def sigma(valid, standing):
        out = tell(annealer, state, x_new, Found(better, valid=jnp.asarray(valid), standing=jnp.asarray(standing)),
                   params, Step(cool=False))
        return float(out.sigma[0])

    six_fell = np.arange(P) >= 4
    assert sigma(~six_fell, np.ones(P, bool)) == pytest.approx(0.1 * np.exp(-rate * 0.6 / 0.3), rel=1e-5)
    assert sigma(np.zeros(P, bool), np.ones(P, bool)) == pytest.approx(0.1 * np.exp(-rate / 0.3), rel=1e-5)
    # the six came from fallen points: no fall counts, the acceptance rules (1 - 0.3)
    assert sigma(~six_fell, ~six_fell) == pytest.approx(0.1 * np.exp(rate * 0.7), rel=1e-5)
    # two of the ten standing points' steps fell: 0.2 <= max_fall, the acceptance rules
    two_fell = np.arange(P) >= 8
    assert sigma(~two_fell, np.ones(P, bool)) == pytest.approx(0.1 * np.exp(rate * 0.7), rel=1e-5)


def test_falls_take_the_step_below_sigma_min_and_acceptance_lifts_it_back_gradually():
    """Falls shrink the step to sigma_fall_min, below the acceptance rule's floor sigma_min (a
    knife-edged basin); once they stop, acceptance grows it at its own rate from there, and a
    low acceptance stops shrinking it where it is; above sigma_min, sigma_min is the floor."""
    P, rate = 4, 0.5
    annealer = Walkers(pop_size=P, num_dims=2)
    params = params_for(annealer, sigma0=0.01, sigma_min=0.01, sigma_fall_min=0.001, adapt_rate=rate,
                        target_accept=0.3, max_fall=0.3, sigma_max=1.0)
    state = init(annealer, jax.random.key(2), jnp.full(2, 0.5), jnp.full(P, 10.0), params)
    standing = jnp.ones(P, bool)

    def step(state, cost, valid):
        state, x_new = ask(annealer, state, params)
        return tell(annealer, state, x_new, Found(jnp.full(P, cost), valid=jnp.asarray(valid), standing=standing), params,
                    Step(cool=False))

    s = state
    for _ in range(3):  # every step falls: 0.01 e^{-5/3} = 0.0019, then the floor 0.001
        s = step(s, 0.0, np.zeros(P, bool))
    np.testing.assert_allclose(s.sigma, 0.001, rtol=1e-5)
    up = step(s, 0.0, np.ones(P, bool))  # all accepted, none fell: e^{0.5 * 0.7}, not back to 0.01
    np.testing.assert_allclose(up.sigma, 0.001 * np.exp(rate * 0.7), rtol=1e-5)
    stuck = step(up, 1e9, np.ones(P, bool))  # none accepted: no shrink below where it is
    np.testing.assert_allclose(stuck.sigma, up.sigma, rtol=1e-6)
    high = s._replace(sigma=jnp.full(P, 0.0105))
    np.testing.assert_allclose(step(high, 1e9, np.ones(P, bool)).sigma, 0.01, rtol=1e-6)


def test_step_scale_gives_each_coordinate_its_step():
    P = 20000
    annealer = Walkers(pop_size=P, num_dims=2)
    params = params_for(annealer, sigma0=0.02, step_scale=jnp.array([1.0, 0.25]))
    _, y = ask(annealer, init(annealer, jax.random.key(8), jnp.full(2, 0.5), jnp.zeros(P), params), params)
    std = np.asarray(y).std(axis=0)
    np.testing.assert_allclose(std, [0.02, 0.005], rtol=0.03)


def test_walkers_descend_a_sphere_faster_than_independent_chains():
    """36-D sphere, 16 members, one stage of 183 iterations cooling to 1e-4 of its start: the
    walkers reach 2 % of the start value on every seed (1.1-1.4 % measured), 16 independent
    chains, whose best progresses only as fast as one (1+1) walk, stay above 20 % (32-47 %)."""
    cost = sphere36
    start = float(cost(jnp.full(36, 0.5)))
    iters = 183
    base = dict(t0=1.0, cooling=1e-4 ** (1 / iters), sigma0=0.08, sigma_min=0.005, sigma_max=0.3, adapt_rate=0.3,
                t_min=1e-6)
    for seed in range(3):
        best = {}
        for mode in (Walkers, Chains):
            annealer = mode(pop_size=16, num_dims=36)
            params = params_for(annealer, **base)

            def step(state, _):
                at = Step(restart=state.iteration == 0)
                state, x = annealer.ask(state, params, at)
                return annealer.tell(state, x, cost(x), params, at), None

            @jax.jit
            def run(key):
                x0 = jnp.full((16, 36), 0.5)
                return jax.lax.scan(step, annealer.init(key, x0, cost(x0), params), None, length=iters)[0]

            best[mode.modes[0]] = float(Annealer.best(run(jax.random.key(seed)))[1])
        assert best["walkers"] < 0.02 * start, (seed, best, start)
        assert best["chains"] > 0.2 * start, (seed, best, start)


def test_tempering_ladder():
    P, ratio = 5, 2.0
    annealer = Tempering(pop_size=P, num_dims=3, ladder_ratio=ratio)
    ladder = ratio ** -np.arange(P)  # rung 0 at the schedule's temperature, the others below it
    params = params_for(annealer, t0=0.5, cooling=0.9)
    state = init(annealer, jax.random.key(11), jnp.full(3, 0.5), jnp.zeros(P), params)
    np.testing.assert_allclose(np.asarray(state.temperature), 0.5 * ladder, rtol=1e-6)
    state = _random_tells(annealer, params)
    np.testing.assert_allclose(np.asarray(state.temperature), 0.5 * 0.9 ** 6 * ladder, rtol=1e-5)
    # a restart sets the top rung from the uphill moves, and the ladder hangs below it
    out = _restart(annealer, params, [0.2, 0.4, 0.6, -1.0, 0.8], None, 7.0)
    np.testing.assert_allclose(np.asarray(out.temperature), 0.5 / np.log(2.0) * ladder, rtol=1e-5)
    params = params_for(annealer, t0=1.0, cooling=0.5, t_min=0.05)  # the floor holds every rung
    state = _random_tells(annealer, params, n=2)
    np.testing.assert_allclose(np.asarray(state.temperature), np.maximum(0.25 * ladder, 0.05), rtol=1e-5)


def _exchange_step(P, f0, iteration):
    """One tell in "tempering" where no proposal is accepted (f_new = inf), so only exchanges move states."""
    annealer = Tempering(pop_size=P, num_dims=2, ladder_ratio=10.0)
    params = params_for(annealer, t0=1.0, cooling=1.0)
    x0 = jnp.stack([jnp.full(2, 0.1 * (i + 1)) for i in range(P)])
    state = init(annealer, jax.random.key(12), x0, jnp.asarray(f0), params)
    state = state._replace(iteration=jnp.asarray(iteration, jnp.int32))
    state, x_new = ask(annealer, state, params)
    new = tell(annealer, state, x_new, jnp.full(P, jnp.inf), params)
    assert not np.any(np.asarray(new.accepted))
    np.testing.assert_allclose(np.asarray(new.temperature), 10.0 ** -np.arange(P), rtol=1e-6)  # rungs keep theirs
    return np.asarray(x0), np.asarray(new.x), np.asarray(new.f)


def test_tempering_exchange():
    # the hotter rung (0) holds a much lower cost: (f0 - f1)(1/T0 - 1/T1) = -100 * -9 > 0, probability 1
    x0, x, f = _exchange_step(2, [0.0, 100.0], iteration=0)
    np.testing.assert_array_equal(x, x0[::-1])
    np.testing.assert_array_equal(f, [100.0, 0.0])
    # the colder rung holds the lower cost by far: probability exp(-900), no exchange
    x0, x, f = _exchange_step(2, [100.0, 0.0], iteration=0)
    np.testing.assert_array_equal(x, x0)
    # odd iterations pair (1, 2), (3, 4): rung 0 keeps its state, the others swap
    x0, x, f = _exchange_step(5, [0.0, 0.0, 100.0, 0.0, 100.0], iteration=1)
    np.testing.assert_array_equal(f, [0.0, 100.0, 0.0, 100.0, 0.0])
    np.testing.assert_array_equal(x, x0[[0, 2, 1, 4, 3]])
    # even iterations pair (0, 1), (2, 3); rung 4 has no partner
    x0, x, f = _exchange_step(5, [0.0, 100.0, 0.0, 100.0, 105.0], iteration=2)
    np.testing.assert_array_equal(f, [100.0, 0.0, 100.0, 0.0, 105.0])
    np.testing.assert_array_equal(x, x0[[1, 0, 3, 2, 4]])


# --- 6: recost ------------------------------------------------------------------------------------

def test_recost_replaces_costs_and_changes_acceptance():
    P = 64
    annealer = Walkers(pop_size=P, num_dims=2)
    params = params_for(annealer, t0=1e-3, adapt_rate=0.0)
    state = init(annealer, jax.random.key(13), jnp.full(2, 0.5), jnp.zeros(P), params)
    state, x_new = ask(annealer, state, params)
    f_new = jnp.ones(P)  # worse by 1 at T = 1e-3: never accepted under the old costs
    assert not np.any(np.asarray(tell(annealer, state, x_new, f_new, params).accepted))

    recosted = jax.jit(annealer.recost)(state, jnp.full(P, 5.0), jnp.full(P, 4.0))
    np.testing.assert_array_equal(np.asarray(recosted.f), 5.0)
    np.testing.assert_array_equal(np.asarray(recosted.best_f), 4.0)
    np.testing.assert_array_equal(np.asarray(recosted.x), np.asarray(state.x))
    after = tell(annealer, recosted, x_new, f_new, params)
    assert np.all(np.asarray(after.accepted))  # now every proposal is an improvement
    np.testing.assert_array_equal(np.asarray(after.best_f), 1.0)

    # at a stage's start each member's best restarts at its current point (the stage's own bests)
    state = state._replace(best_f=jnp.full(P, -3.0), best_x=jnp.zeros((P, 2)))
    reset = recost(annealer, state, jnp.full(P, 2.0), jnp.full(P, -1.0), True)
    np.testing.assert_array_equal(np.asarray(reset.best_f), 2.0)
    np.testing.assert_array_equal(np.asarray(reset.best_x), np.asarray(state.x))


# --- PyTrees, jit, vmap ----------------------------------------------------------------------------

def test_static_strategy_and_vmapped_sweep():
    annealer = Chains(pop_size=4, num_dims=3)
    assert hash(annealer) == hash(Chains(pop_size=4, num_dims=3))
    assert annealer != Walkers(pop_size=4, num_dims=3)  # another mode is another static argument
    with pytest.raises(TypeError):  # the shared machinery alone is no mode
        Annealer(pop_size=4, num_dims=3)
    params = annealer.default_params()
    assert all(isinstance(leaf, jax.Array) for leaf in params)
    # a sweep over two initial temperatures and two step sizes, vmapped over SAParams leaves
    sweep = params._replace(t0=jnp.array([1.0, 0.1]), sigma0=jnp.array([0.2, 0.05]))

    axes = SAParams(*[0 if name in ("t0", "sigma0") else None for name in SAParams._fields])

    def one(p):
        state = init(annealer, jax.random.key(14), jnp.full(3, 0.5), jnp.zeros(4), p)
        state, x_new = ask(annealer, state, p)
        return tell(annealer, state, x_new, jnp.sum(x_new, -1), p)

    out = jax.jit(jax.vmap(one, in_axes=(axes,)))(sweep)
    assert isinstance(out, SAState) and isinstance(sweep, SAParams)
    assert out.x.shape == (2, 4, 3) and out.temperature.shape == (2, 4)
    np.testing.assert_allclose(np.asarray(out.temperature[:, 0]), [0.995, 0.0995], rtol=1e-6)
    assert out.iteration.dtype == jnp.int32 and np.all(np.asarray(out.iteration) == 1)
    assert jnp.issubdtype(out.key.dtype, jax.dtypes.prng_key)
    # a raw uint32 key is accepted too
    state = init(annealer, jax.random.PRNGKey(0), jnp.full(3, 0.5), jnp.zeros(4), params)
    assert jnp.issubdtype(state.key.dtype, jax.dtypes.prng_key)


# --- a noisy objective ----------------------------------------------------------------------------

N_NOISY, S_NOISE = 10, 0.02
C_NOISY = 0.5 + 0.2 * jnp.sin(jnp.arange(N_NOISY))


def noisy_sphere(x, keys):
    """A sphere whose optimum each evaluation displaces by N(0, S_NOISE^2 I), like a rollout's random
    initial state: the noise depends on the point, so common random numbers do not cancel it."""
    shift = jax.vmap(lambda k: jax.random.normal(k, (N_NOISY,)))(keys) * S_NOISE
    return jnp.sum((x - C_NOISY - shift) ** 2, -1)


def true_value(x):  # its mean over the noise
    return jnp.sum((x - C_NOISY) ** 2, -1) + N_NOISY * S_NOISE ** 2


def noise_sd(x):  # its standard deviation over the noise at x
    return jnp.sqrt(4 * S_NOISE ** 2 * jnp.sum((x - C_NOISY) ** 2, -1) + 2 * N_NOISY * S_NOISE ** 4)


@jax.jit(static_argnums=(0, 1))
def _noisy_run(paired, noisy, seed):
    """700 iterations of 16 chains; `paired`: the current points re-evaluated under their proposals'
    keys (the documented protocol), else compared with their stored costs. Returns the mean
    acceptance, the population's best, its stored cost and its mean over 8 fresh keys."""
    P, iters = 16, 700
    annealer = Chains(pop_size=P, num_dims=N_NOISY)
    params = params_for(annealer, t0=0.01, cooling=0.995, sigma0=0.08)
    key = jax.random.key(seed)
    cost = noisy_sphere if noisy else (lambda x, keys: true_value(x))
    x0 = jnp.full((P, N_NOISY), 0.5)
    state = annealer.init(key, x0, cost(x0, jax.random.split(key, P)), params)

    def step(state, it):
        keys = jax.random.split(jax.random.fold_in(key, it), P)
        state, x_new = annealer.ask(state, params)
        if paired:
            state = annealer.recost(state, cost(state.x, keys), state.best_f)
        state = annealer.tell(state, x_new, cost(x_new, keys), params)
        return state, jnp.mean(state.accepted)

    state, acc = jax.lax.scan(step, state, jnp.arange(1, iters + 1))
    best_x, best_f = Annealer.best(state)
    fresh = noisy_sphere(jnp.broadcast_to(best_x, (8, N_NOISY)), jax.random.split(jax.random.fold_in(key, 10 ** 6), 8))
    return jnp.mean(acc), best_x, best_f, jnp.mean(fresh)


@pytest.mark.parametrize("seed", [0, 1])
def test_noisy_objective_paired_acceptance_and_honest_best(seed):
    clean_acc = float(_noisy_run(True, False, seed)[0])
    acc, best_x, _, fresh = _noisy_run(True, True, seed)
    stored_acc, stored_x, stored_f, _ = _noisy_run(False, True, seed)
    # Acceptance: with common random numbers it stays at its noise-free level (0.24-0.25 in both over
    # seeds 0-2); against stored costs a lucky draw holds each chain and it falls to about 0.10.
    assert float(acc) > 0.8 * clean_acc, (float(acc), clean_acc)
    assert float(stored_acc) < 0.6 * clean_acc  # the failure the protocol removes is really there
    # The reported best, re-evaluated on 8 fresh keys, is within one noise SD of its true value;
    # its stored cost, the lowest of many draws, is not (about 2 SD low over seeds 0-2).
    sd = float(noise_sd(best_x))
    assert abs(float(fresh) - float(true_value(best_x))) < sd, (float(fresh), float(true_value(best_x)), sd)
    assert float(true_value(stored_x)) - float(stored_f) > sd


# --- the bounded tempering ladder, NaN-safe best --------------------------------------------------

def test_tempering_ladder_is_bounded_at_any_population():
    P, ratio, rungs = 4096, 1.5, 8
    annealer = Tempering(pop_size=P, num_dims=3, ladder_ratio=ratio, rungs=rungs)
    params = params_for(annealer, t0=1.0, cooling=0.995)
    state = init(annealer, jax.random.key(15), jnp.full(3, 0.5), jnp.zeros(P), params)
    T = np.asarray(state.temperature)
    assert np.all(np.isfinite(T)) and T.max() == 1.0 and T.min() == pytest.approx(ratio ** -(rungs - 1), rel=1e-6)
    np.testing.assert_allclose(T, ratio ** -(np.arange(P) % rungs), rtol=1e-6)  # replicas of one ladder
    for k in range(3):  # restarted at every tell: still finite, still the same ladder
        state, x_new = ask(annealer, state, params)
        state = tell(annealer, state, x_new, jax.random.normal(jax.random.key(k), (P,)), params, Step(restart=True))
    T = np.asarray(state.temperature)
    assert np.all(np.isfinite(T))
    np.testing.assert_allclose(T / T[0], ratio ** -(np.arange(P) % rungs), rtol=1e-5)
    from mjx_infant import experiment
    from mjx_infant.errors import ConfigError

    with pytest.raises(ConfigError, match=r"anneal.ladder_ratio 1000000.0 \*\* \(anneal.rungs 8 - 1\) must stay below"):
        experiment.load(None, ["anneal.mode=tempering", "anneal.ladder_ratio=1e6"])
    experiment.load(None, ["anneal.mode=walkers", "anneal.ladder_ratio=1e6"])  # the ladder is tempering's alone


def test_exchange_stays_inside_a_replica():
    # rungs 2: replicas (0, 1), (2, 3). Odd iterations would pair (1, 2), across replicas: no exchange,
    # although the hotter member 2 holds a far lower cost than member 1.
    annealer = Tempering(pop_size=4, num_dims=2, ladder_ratio=10.0, rungs=2)
    params = params_for(annealer, t0=1.0, cooling=1.0)
    x0 = jnp.stack([jnp.full(2, 0.1 * (i + 1)) for i in range(4)])
    state = init(annealer, jax.random.key(16), x0, jnp.array([100.0, 100.0, 0.0, 100.0]), params)
    np.testing.assert_allclose(np.asarray(state.temperature), [1.0, 0.1, 1.0, 0.1], rtol=1e-6)
    s, x_new = ask(annealer, state._replace(iteration=jnp.asarray(1, jnp.int32)), params)
    np.testing.assert_array_equal(np.asarray(tell(annealer, s, x_new, jnp.full(4, jnp.inf), params).f),
                                  [100.0, 100.0, 0.0, 100.0])
    # inside a replica it does exchange (even iterations): member 2's low cost moves to its colder rung 3
    s, x_new = ask(annealer, state, params)
    np.testing.assert_array_equal(np.asarray(tell(annealer, s, x_new, jnp.full(4, jnp.inf), params).f),
                                  [100.0, 100.0, 100.0, 0.0])


def test_population_best_skips_nan():
    annealer = Walkers(pop_size=4, num_dims=2)
    params = annealer.default_params()
    state = init(annealer, jax.random.key(17), jax.random.uniform(jax.random.key(18), (4, 2)),
                 jnp.array([jnp.nan, 2.0, 1.0, jnp.nan]), params)
    x, f = jax.jit(Annealer.best)(state)
    assert float(f) == 1.0
    np.testing.assert_array_equal(np.asarray(x), np.asarray(state.best_x[2]))
    x, f = jax.jit(Annealer.best)(state._replace(best_f=jnp.full(4, jnp.nan)))
    assert np.isnan(float(f)) and int(best_index(jnp.full(4, jnp.nan))) == 0


def test_selection_resamples_by_boltzmann_weight():
    """Systematic resampling: member j's state goes to floor or ceil of P w_j members, with
    w_j = exp(-s (f_j - min f) / T) normalised, and travels with its point, step size and aux;
    every member's best stays its own. Proposals that cannot be accepted isolate the step."""
    P, T, s = 400, 0.5, 2.0
    annealer = Chains(pop_size=P, num_dims=1)
    params = params_for(annealer, t0=T, cooling=1.0, selection=s, adapt_rate=0.0)
    f0 = jax.random.uniform(jax.random.key(5), (P,), maxval=2.0)
    x0 = jnp.linspace(0.0, 1.0, P)[:, None]
    state = init(annealer, jax.random.key(3), x0, f0, params, aux0={"source": jnp.arange(P)})
    state = state._replace(sigma=0.01 + 0.1 * x0[:, 0])
    s1, x_new = ask(annealer, state, params)
    out = tell(annealer, s1, x_new, Found(jnp.full(P, jnp.inf), aux={"source": jnp.full(P, -1)}), params)
    source = np.asarray(out.aux["source"])
    w = np.exp(-s * (np.asarray(f0, np.float64) - float(np.min(f0))) / T)
    expected = P * w / w.sum()
    copies = np.bincount(source, minlength=P)
    assert np.all((copies >= np.floor(expected) - 1e-3) & (copies <= np.ceil(expected) + 1e-3))
    assert copies[np.argmin(np.asarray(f0))] >= 2 and (copies == 0).sum() > P // 4  # it does select
    np.testing.assert_array_equal(np.asarray(out.x), np.asarray(x0)[source])
    np.testing.assert_array_equal(np.asarray(out.f), np.asarray(f0)[source])
    np.testing.assert_array_equal(np.asarray(out.sigma), np.asarray(state.sigma)[source])
    np.testing.assert_array_equal(np.asarray(out.best_f), np.asarray(f0))


def test_selection_zero_is_the_independent_chains_bit_for_bit():
    annealer = Chains(pop_size=8, num_dims=5)
    cost = lambda x: jnp.sum((x - 0.3) ** 2, -1)  # noqa: E731
    a = make_run(annealer, params_for(annealer), cost, 50)(jax.random.key(4), jnp.full(5, 0.5))
    b = make_run(annealer, params_for(annealer, selection=0.0), cost, 50)(jax.random.key(4), jnp.full(5, 0.5))
    np.testing.assert_array_equal(np.asarray(a.x), np.asarray(b.x))
    c = make_run(annealer, params_for(annealer, selection=1.0), cost, 50)(jax.random.key(4), jnp.full(5, 0.5))
    assert not np.array_equal(np.asarray(a.x), np.asarray(c.x))


def test_selection_speeds_a_smooth_descent():
    """On a 36-D sphere at 16 chains, following the winners reaches a lower best in 300 iterations
    on every seed (docs/benchmarks.md measures how much faster)."""
    annealer = Chains(pop_size=16, num_dims=36)
    cost = sphere36
    base = dict(t0=1.0, cooling=0.995, sigma0=0.08, sigma_min=0.005, sigma_max=0.3)
    for seed in range(3):
        runs = [make_run(annealer, params_for(annealer, selection=sel, **base), cost, 300)(jax.random.key(seed),
                                                                                         jnp.full(36, 0.5))
                for sel in (0.0, 1.0)]
        independent, selected = (float(Annealer.best(r)[1]) for r in runs)
        assert selected < 0.5 * independent, seed


def test_selection_is_refused_outside_chains():
    import mjx_infant
    from mjx_infant.errors import ConfigError

    for mode in ("tempering", "walkers"):
        with pytest.raises(ConfigError, match=f"anneal.selection 1.0 must be 0 with anneal.mode {mode}"):
            mjx_infant.load(None, [f"anneal.mode={mode}", "anneal.selection=1"])


# --- the develop program on a noisy objective -------------------------------------------------------

def _fake_rollout(space):
    """make_rollout's stand-in: tracking = a sphere in the unit box whose optimum each rollout key
    displaces (the initial-state noise), every other term 0."""
    from mjx_infant.control.rollout import Result, Terms

    def make(infant, sp, episode, worlds=1):
        def rollout(p, key, g):
            x = sp.to_unit(p)
            c = 0.5 + 0.2 * jnp.sin(jnp.arange(x.shape[-1]))
            d = jnp.sum((x - c - S_NOISE * jax.random.normal(key, x.shape)) ** 2)
            zero = jnp.zeros((), jnp.float32)
            return Result(Terms(tracking=d, forward=zero, distance=zero, power=zero, eye_height=zero,
                                fell=jnp.zeros((), bool), fall_time=zero, nonfinite=jnp.zeros((), bool),
                                nonfinite_time=zero), None)
        return rollout
    return make


@pytest.mark.parametrize("noise", ["paired", "stored"])
def test_develop_program_on_a_noisy_objective(infant, monkeypatch, noise):
    from mjx_infant import experiment
    from mjx_infant.optim import development

    cfg = experiment.load(None, [f"anneal.noise={noise}", "anneal.population=16", "anneal.init_spread=0",
                                 "anneal.stage_cooling=0.01", "anneal.best_evals=8",
                                 "anneal.sigma0=0.08",
                                 "schedule.order=[efficient]", "schedule.stages.efficient.iterations=400"])
    monkeypatch.setattr(development.rollout, "make_rollout", _fake_rollout(experiment.space(cfg)))
    dev = experiment.make_run(cfg, infant, chunk=400)
    kn = experiment.knobs(cfg, dev.space)
    state = jax.jit(dev.init)(kn)
    assert np.unique(np.asarray(state.search.f)).size == 1  # the start point's cost: one draw for every chain
    state, m = jax.jit(dev.chunk)(state, kn)
    acc = float(np.mean(np.asarray(m["acceptance"])))
    x = jnp.asarray(m["best_x"][-1])
    c = 0.5 + 0.2 * jnp.sin(jnp.arange(x.size))
    alpha = float(m["alpha"][-1]) / cfg.objective.tracking_ref  # U = alpha tracking / tracking_ref here
    true = alpha * float(jnp.sum((x - c) ** 2) + x.size * S_NOISE ** 2)
    sd = alpha * float(jnp.sqrt(4 * S_NOISE ** 2 * jnp.sum((x - c) ** 2) + 2 * x.size * S_NOISE ** 4))
    # the race's champion is honest in either mode: its mean within one noise SD of the truth, and so is its spread
    assert abs(float(m["best_U_mean"][-1]) - true) < sd, (float(m["best_U_mean"][-1]), true, sd)
    assert 0.3 * sd < float(m["best_U_std"][-1]) < 3 * sd
    if noise == "paired":
        assert acc > 0.2, acc  # the step size adapts at its target acceptance (0.3)
    else:
        i = int(np.argmin(np.asarray(state.search.best_f)))  # the lowest stored draw is biased low
        drawn = alpha * float(jnp.sum((state.search.best_x[i] - c) ** 2) + x.size * S_NOISE ** 2)
        assert drawn - float(m["draw_best_U"][-1]) > sd


def test_random_start_draws_each_chains_phases_and_keeps_the_rest(infant, monkeypatch):
    from mjx_infant import experiment
    from mjx_infant.optim import development

    over = ["anneal.population=64", "anneal.random_start=[gamma]", "schedule.order=[efficient]",
            "schedule.stages.efficient.iterations=5"]
    cfg = experiment.load(None, over)
    monkeypatch.setattr(development.rollout, "make_rollout", _fake_rollout(experiment.space(cfg)))
    dev = experiment.make_run(cfg, infant, chunk=5)
    phases = dev.space.group_mask(("gamma",)) > 0
    state = jax.jit(dev.init)(experiment.knobs(cfg, dev.space))
    x = np.asarray(state.search.x)
    assert np.all(x[:, ~phases] == 0.5)  # the gains and the twist start at the middle, bit for bit
    assert np.unique(x[:, phases]).size == 64 * phases.sum()  # every chain its own phases
    assert 0.35 < x[:, phases].mean() < 0.65 and x[:, phases].min() < 0.1 and x[:, phases].max() > 0.9
    assert np.unique(np.asarray(state.search.f)).size == 64  # P different points, each evaluated
    again = jax.jit(dev.init)(experiment.knobs(experiment.load(None, over), dev.space))
    other = jax.jit(dev.init)(experiment.knobs(experiment.load(None, [*over, "anneal.seed=1"]), dev.space))
    assert np.array_equal(np.asarray(again.search.x), x) and not np.array_equal(np.asarray(other.search.x), x)


def _falling_rollout(space, region=4, edge=0.8):
    """make_rollout's stand-in with falls: a point stands only where its first `region` unit
    coordinates all exceed `edge` (a small corner of the box, away from the middle start); there
    tracking is a sphere around 0.9, and a fall is flat (tracking 1 wherever it falls), so a fallen
    point's steps carry no signal, as on the crawl, where most untrained changes fall alike."""
    from mjx_infant.control.rollout import Result, Terms

    def make(infant, sp, episode, worlds=1):
        def rollout(p, key, g):
            x = sp.to_unit(p)
            fell = ~jnp.all(x[:region] > edge)
            tracking = jnp.where(fell, 1.0, jnp.sum((x[:region] - 0.9) ** 2))
            zero = jnp.zeros((), jnp.float32)
            return Result(Terms(tracking=tracking, forward=zero, distance=zero, power=zero, eye_height=zero,
                                fell=fell, fall_time=zero, nonfinite=jnp.zeros((), bool), nonfinite_time=zero), None)
        return rollout
    return make


@pytest.mark.parametrize("mode", ["chains", "walkers"])
def test_a_population_started_on_a_fall_stands_by_the_stage_end(infant, monkeypatch, mode):
    """Every member starts on a point that falls (the untrained crawl does), and only a corner of
    the box stands. Once a member has found it, the population must search from standing points:
    over the stage's last fifth fewer than half of the proposals fall. Walkers resample toward the
    standing; chains restart a fallen chain from a standing one."""
    from mjx_infant import experiment
    from mjx_infant.optim import development

    cfg = experiment.load(None, [f"anneal.mode={mode}", "anneal.population=16", "anneal.best_evals=2",
                                 "episode.init_noise=0", "anneal.noise=stored",
                                 "schedule.order=[efficient]", "schedule.stages.efficient.iterations=100"])
    monkeypatch.setattr(development.rollout, "make_rollout", _falling_rollout(experiment.space(cfg)))
    dev = experiment.make_run(cfg, infant, chunk=100)
    kn = experiment.knobs(cfg, dev.space)
    state = jax.jit(dev.init)(kn)
    assert bool(np.all(np.asarray(state.search.aux.fell)))  # the start falls
    state, m = jax.jit(dev.chunk)(state, kn)
    fell = np.asarray(m["fell_mean"])
    assert fell[:10].mean() > 0.9, fell[:10]  # the corner is rare: the first proposals fall
    assert fell[-20:].mean() < 0.5, fell[-20:]


def _fragile_rollout(space, stand=0.4):
    """make_rollout's stand-in with two standing regions and flat falls elsewhere: near the
    start, where the first unit coordinate exceeds 0.62, a point stands in only `stand` of the
    initial states, each point on its own (as a knife-edged crawl's neighbours do); farther,
    where the second exceeds 0.8, every point stands, at a slightly worse tracking."""
    from mjx_infant.control.rollout import Result, Terms

    def make(infant, sp, episode, worlds=1):
        def rollout(p, key, g):
            x = sp.to_unit(p)
            lucky = jax.random.uniform(jax.random.fold_in(key, jnp.int32(x[0] * 2 ** 22))) < stand
            robust = x[1] > 0.8
            fell = ~(robust | ((x[0] > 0.62) & lucky))
            tracking = jnp.where(fell, 1.0, jnp.where(robust, 0.3, 0.2))
            zero = jnp.zeros((), jnp.float32)
            return Result(Terms(tracking=tracking, forward=zero, distance=zero, power=zero, eye_height=zero,
                                fell=fell, fall_time=zero, nonfinite=jnp.zeros((), bool), nonfinite_time=zero), None)
        return rollout
    return make


def test_chains_restarted_at_a_rate_leave_a_fragile_first_stand_for_a_robust_one(infant, monkeypatch):
    """The first standing region found stands in 40 % of the initial states; a robust one lies
    farther off. Restarting every fallen chain at once (`restart_rate` 1) sends all chains to the
    fragile region as soon as one stands there, and most seeds end the stage with most proposals
    falling; at the default rate (0.2) fallen chains search on for a few iterations, find the
    robust region, and every seed ends with fewer than half falling. 4 seeds per rate, measured:
    0.54-0.67 on 3 of 4 at rate 1 (the fourth found the robust region first), 0.12-0.27 at 0.2."""
    from mjx_infant import experiment
    from mjx_infant.optim import development

    base = ["anneal.mode=chains", "anneal.population=16", "anneal.best_evals=2",
            "schedule.order=[efficient]", "schedule.stages.efficient.iterations=60"]
    cfgs = [experiment.load(None, [*base, f"anneal.seed={seed}", f"anneal.restart_rate={rate}"])
            for rate in (1.0, 0.2) for seed in range(4)]
    monkeypatch.setattr(development.rollout, "make_rollout", _fragile_rollout(experiment.space(cfgs[0])))
    dev = experiment.make_run(cfgs[0], infant, chunk=60)
    kn = jax.tree.map(lambda *leaves: jnp.stack(leaves), *[experiment.knobs(c, dev.space) for c in cfgs])
    state = jax.jit(jax.vmap(dev.init))(kn)
    state, m = jax.jit(jax.vmap(dev.chunk))(state, kn)
    end = np.asarray(m["fell_mean"])[:, -12:].mean(axis=1)  # the stage's last fifth
    robust = np.mean(np.asarray(state.search.x)[..., 1] > 0.8, axis=1)
    at_once, at_rate = end[:4], end[4:]
    assert np.sum(at_once > 0.5) >= 3, end
    assert np.all(at_rate < 0.5) and np.all(robust[4:] > 0.5), (end, robust)


def test_a_fallen_chain_restarts_from_a_standing_chain():
    """After the Metropolis test, each chain whose current point fell (a rejected proposal from a
    fallen point, or an accepted one that fell) takes, with probability `restart_rate`, the point,
    cost, aux and step size of a standing chain drawn uniformly; standing chains and every chain's
    best stay; with no chain standing nothing moves."""
    P = 400
    annealer = Chains(pop_size=P, num_dims=1)
    params = params_for(annealer, t0=1e-3, cooling=1.0, adapt_rate=0.0, restart_rate=1.0)
    x0 = jnp.linspace(0.0, 1.0, P)[:, None]
    f0 = jnp.arange(P, dtype=jnp.float32)
    state = init(annealer, jax.random.key(1), x0, f0, params, aux0={"source": jnp.arange(P)})
    state = state._replace(sigma=0.01 + 0.1 * x0[:, 0])
    s1, x_new = ask(annealer, state, params)
    standing = np.zeros(P, bool)
    standing[[3, 7]] = True  # two donors
    f_new = np.full(P, 1e6, np.float32)  # every proposal rejected ...
    f_new[5] = -1.0  # ... but member 5's, which fell: accepted at any T
    out = tell(annealer, s1, x_new, Found(jnp.asarray(f_new), aux={"source": jnp.full(P, -1)},
                                          valid=jnp.zeros(P, bool), standing=jnp.asarray(standing)), params)
    assert bool(out.accepted[5]) and int(np.sum(np.asarray(out.accepted))) == 1
    source = np.asarray(out.aux["source"])
    assert source[3] == 3 and source[7] == 7
    assert set(source) == {3, 7}  # member 5's accepted fall too
    assert 150 < np.sum(source == 3) < 250  # uniform over the donors (binomial(400, 1/2): SD 10)
    np.testing.assert_array_equal(np.asarray(out.x), np.asarray(x0)[source])
    np.testing.assert_array_equal(np.asarray(out.f), np.asarray(f0)[source])
    np.testing.assert_array_equal(np.asarray(out.sigma), np.asarray(state.sigma)[source])
    best = np.asarray(f0).copy()
    best[5] = -1.0
    np.testing.assert_array_equal(np.asarray(out.best_f), best)  # each chain's best stays its own
    # at restart_rate 0.25 about a quarter of the 398 fallen chains restart (binomial: SD 8.6), the rest stay
    out = tell(annealer, s1, x_new, Found(jnp.asarray(f_new), aux={"source": jnp.full(P, -1)},
                                          valid=jnp.zeros(P, bool), standing=jnp.asarray(standing)),
               params._replace(restart_rate=jnp.asarray(0.25)))
    source = np.asarray(out.aux["source"])
    fallen = np.setdiff1d(np.arange(P), [3, 7])
    restarted = np.isin(source[fallen], [3, 7])
    assert 70 < restarted.sum() < 130
    stayed = fallen[~restarted]
    np.testing.assert_array_equal(source[stayed], np.where(stayed == 5, -1, stayed))
    # none standing: the state is the Metropolis step's alone
    out = tell(annealer, s1, x_new, Found(jnp.asarray(f_new), aux={"source": jnp.full(P, -1)},
                                          valid=jnp.zeros(P, bool), standing=jnp.zeros(P, bool)), params)
    expected = np.arange(P)
    expected[5] = -1
    np.testing.assert_array_equal(np.asarray(out.aux["source"]), expected)
    # walkers have no such restart (they resample only when T falls): their fallen members stay
    walkers = Walkers(pop_size=P, num_dims=1)
    s = init(walkers, jax.random.key(1), x0, f0, params, aux0={"source": jnp.arange(P)})
    s, x_new = ask(walkers, s, params)
    out = tell(walkers, s, x_new, Found(jnp.full(P, 1e6), aux={"source": jnp.full(P, -1)},
                                        valid=jnp.zeros(P, bool), standing=jnp.asarray(standing)), params)
    np.testing.assert_array_equal(np.asarray(out.aux["source"]), np.arange(P))
