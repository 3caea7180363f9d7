"""The oscillator network of `cpg`: entrainment (eqs. 7-9), phase reset, stages, eq. 10 tips."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from mjx_infant.control import cpg

TWO_PI = 2 * np.pi
GAMMA = np.array([0.0, np.pi, 1.5 * np.pi, 0.5 * np.pi])  # a lateral-sequence crawl
GAMMA_B = 0.3
DUTY = 0.7
OMEGA = TWO_PI * 0.8


@pytest.fixture
def x64():
    with jax.enable_x64(True):
        yield


def circ(a, b):
    """Signed circular difference a - b in [-pi, pi)."""
    return np.mod(np.asarray(a) - np.asarray(b) + np.pi, TWO_PI) - np.pi


def run(state, n, dt, coupling, omega=OMEGA, gamma=GAMMA):
    def body(s, _):
        return cpg.step(s, dt, omega, gamma, GAMMA_B, coupling, jnp.zeros(4, bool), DUTY), None
    return jax.lax.scan(body, state, None, length=n)[0]


def state_of(pace, limb, torso, stance=None):
    limb = jnp.asarray(limb, dtype=float)
    stance = limb < TWO_PI * DUTY if stance is None else jnp.asarray(stance)
    return cpg.CPGState(jnp.asarray(pace, dtype=float), limb, jnp.asarray(torso, dtype=float), stance)


def test_pacemaker_advances_exactly(x64):
    n, dt = 1000, 0.01
    out = run(cpg.init(GAMMA, GAMMA_B, DUTY), n, dt, coupling=5.0)
    assert abs(circ(out.pace, OMEGA * n * dt)) < 1e-9


def test_large_coupling_locks_to_pacemaker(x64):
    rng = np.random.default_rng(0)
    start = state_of(0.0, rng.uniform(0, TWO_PI, 4), rng.uniform(0, TWO_PI))
    out = run(start, 2000, 0.005, coupling=30.0)
    np.testing.assert_allclose(circ(out.limb, out.pace + GAMMA), 0.0, atol=1e-6)
    assert abs(circ(out.torso, out.pace + GAMMA_B)) < 1e-6


def test_step_integrates_the_coupling_law(x64):
    # d phi_i/dt = omega + K sin(phi_pace + gamma_i - phi_i), against fine RK4; no stage event
    pace, k, dt = 0.4, 3.0, 0.02
    limb = np.array([0.2, 3.0, 5.1, 3.7])  # every limb well inside its stage
    torso = 1.5

    def f(t, phi, gamma):
        return OMEGA + k * np.sin(pace + OMEGA * t + gamma - phi)

    def rk4(phi, gamma, n=1000):
        h = dt / n
        for i in range(n):
            t = i * h
            k1 = f(t, phi, gamma)
            k2 = f(t + h / 2, phi + h / 2 * k1, gamma)
            k3 = f(t + h / 2, phi + h / 2 * k2, gamma)
            k4 = f(t + h, phi + h * k3, gamma)
            phi = phi + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
        return phi

    out = cpg.step(state_of(pace, limb, torso), dt, OMEGA, GAMMA, GAMMA_B, k, jnp.zeros(4, bool), DUTY)
    np.testing.assert_allclose(circ(out.limb, rk4(limb, GAMMA)), 0.0, atol=1e-10)
    assert abs(circ(out.torso, rk4(torso, GAMMA_B))) < 1e-10


def test_touchdown_resets_swing_limb_only():
    swing, support = 0.9 * TWO_PI, 1.0
    state = state_of(0.0, [swing, support, 2.0, 2.5], 0.0)
    assert not state.stance[0] and state.stance[1]
    touch = jnp.array([True, True, False, False])
    args = (0.005, OMEGA, GAMMA, GAMMA_B, 4.0)
    out = cpg.step(state, *args, touch, DUTY)
    ref = cpg.step(state, *args, jnp.zeros(4, bool), DUTY)
    assert float(out.limb[0]) == 0.0 and bool(out.stance[0])
    assert not bool(ref.stance[0]) and float(ref.limb[0]) > swing  # without touchdown it kept swinging
    np.testing.assert_array_equal(out.limb[1:], ref.limb[1:])
    np.testing.assert_array_equal(out.stance[1:], ref.stance[1:])
    # the reset decays: the limb re-locks to the pacemaker
    later = run(out, 2000, 0.005, coupling=4.0)
    assert abs(circ(later.limb[0], later.pace + GAMMA[0])) < 1e-3


def test_touchdown_is_debounced_and_late_in_swing():
    dt, debounce, min_swing = 0.01, 0.02, 0.5
    th = TWO_PI * DUTY
    late, early, support = th + 0.6 * (TWO_PI - th), th + 0.2 * (TWO_PI - th), 1.0
    state = state_of(0.0, [late, early, support, late], 0.0)
    contact = jnp.array([True, True, True, False])

    def touch(held):
        return cpg.touchdown(held, contact, state, dt, DUTY, debounce, min_swing)

    held, down = touch(jnp.zeros(4))  # first reading in contact: a graze so far
    np.testing.assert_allclose(held, [dt, dt, dt, 0.0])
    np.testing.assert_array_equal(down, [False, False, False, False])
    held, down = touch(held)  # held for the debounce time
    np.testing.assert_array_equal(down, [True, False, False, False])  # too early in the swing; in support; in the air
    held, down = touch(jnp.full(4, 1.0))  # a long contact counts no sooner than min_swing either
    np.testing.assert_array_equal(down, [True, False, False, False])
    # a break in contact starts the count again
    held, down = cpg.touchdown(held, jnp.zeros(4, bool), state, dt, DUTY, debounce, min_swing)
    np.testing.assert_array_equal(held, 0.0)
    assert not down.any()


def test_touchdown_under_jit_vmap():
    rng = np.random.default_rng(4)
    b = 16
    limb = rng.uniform(0, TWO_PI, (b, 4))
    state = cpg.CPGState(jnp.zeros(b), jnp.asarray(limb), jnp.zeros(b), jnp.asarray(limb < TWO_PI * DUTY))
    held = jnp.asarray(rng.choice([0.0, 0.01, 0.05], (b, 4)))
    contact = jnp.asarray(rng.uniform(size=(b, 4)) < 0.7)
    debounce = jnp.asarray(rng.uniform(0.0, 0.05, b))
    args = (0.01, DUTY)
    got = jax.jit(jax.vmap(lambda h, c, s, d: cpg.touchdown(h, c, s, *args, d, 0.5)))(held, contact, state, debounce)
    for i in range(b):
        one = cpg.touchdown(held[i], contact[i], jax.tree.map(lambda x: x[i], state), *args, debounce[i], 0.5)
        np.testing.assert_allclose(got[0][i], one[0], atol=1e-7)
        np.testing.assert_array_equal(got[1][i], one[1])


def test_support_crosses_into_swing():
    dt = 0.005
    threshold = TWO_PI * DUTY
    limb = np.array([threshold - 0.5 * OMEGA * dt, 1.0, 2.0, 3.0])
    state = state_of(limb[0] - GAMMA[0], limb, 0.0)  # limb 0 locked, so it advances by omega dt
    assert bool(state.stance[0])
    out = cpg.step(state, dt, OMEGA, GAMMA, GAMMA_B, 4.0, jnp.zeros(4, bool), DUTY)
    assert float(out.limb[0]) >= threshold and not bool(out.stance[0])


def test_swing_completing_enters_support():
    dt = 0.005
    limb = np.array([TWO_PI - 0.5 * OMEGA * dt, 1.0, 2.0, 3.0])
    out = cpg.step(state_of(limb[0], limb, 0.0), dt, OMEGA, GAMMA, GAMMA_B, 4.0, jnp.zeros(4, bool), DUTY)
    assert 0.0 <= float(out.limb[0]) < OMEGA * dt and bool(out.stance[0])


def test_early_limb_waits_at_stage_start():
    # just reset to 0 while the pacemaker target is 0.3 rad behind: strong coupling pulls it back,
    # but it stays at the start of support instead of slipping into swing
    state = state_of(TWO_PI - 0.3, [0.0, 1.0, 2.0, 3.0], 0.0, stance=[True, True, True, True])
    out = cpg.step(state, 0.005, OMEGA, np.zeros(4), GAMMA_B, 200.0, jnp.zeros(4, bool), DUTY)
    assert float(out.limb[0]) == 0.0 and bool(out.stance[0])


def test_tip_target_stages():
    stride, height = 0.08, 0.03
    neutral = jnp.array([0.01, 0.02, -0.2])
    eps = 1e-4
    th = TWO_PI * DUTY

    def tip(phi):
        return np.asarray(cpg.tip_target(jnp.asarray(phi), DUTY, stride, height, neutral)) - np.asarray(neutral)

    for a, b in ((th - eps, th + eps), (TWO_PI - eps, eps)):  # lift-off, and end of swing -> touch-down
        np.testing.assert_allclose(tip(a), tip(b), atol=1e-3)
    np.testing.assert_allclose(tip(0.0), [stride / 2, 0, 0], atol=1e-6)
    np.testing.assert_allclose(tip(th), [-stride / 2, 0, 0], atol=1e-6)
    support = tip(np.linspace(0, th, 200, endpoint=False))
    swing = tip(np.linspace(th, TWO_PI, 2001, endpoint=False))
    assert np.all(support[:, 2] == 0.0) and np.all(np.diff(support[:, 0]) < 0)
    assert np.all(swing[:, 2] >= 0.0) and abs(swing[:, 2].max() - height) < 1e-6
    assert np.all(np.diff(swing[:, 0]) >= 0)  # the swing returns the tip forward monotonically


def test_torso_twist():
    np.testing.assert_allclose(cpg.torso_twist(jnp.array([0.0, np.pi / 2, 1.0]), 0.4), [0, 0.4, 0.4 * np.sin(1.0)],
                               atol=1e-7)


def test_jit_vmap_matches_single():
    rng = np.random.default_rng(1)
    b = 16
    limb = rng.uniform(0, TWO_PI, (b, 4))
    duty = rng.uniform(0.55, 0.8, b)
    state = cpg.CPGState(jnp.asarray(rng.uniform(0, TWO_PI, b), jnp.float32), jnp.asarray(limb, jnp.float32),
                         jnp.asarray(rng.uniform(0, TWO_PI, b), jnp.float32), jnp.asarray(limb < TWO_PI * duty[:, None]))
    args = [rng.uniform(0.002, 0.05, b), rng.uniform(2, 10, b), rng.uniform(0, TWO_PI, (b, 4)),
            rng.uniform(0, TWO_PI, b), rng.uniform(0, 50, b), rng.uniform(size=(b, 4)) < 0.5, duty]
    args = [jnp.asarray(a, jnp.float32) if a.dtype != bool else jnp.asarray(a) for a in args]
    batched = jax.jit(jax.vmap(cpg.step))(state, *args)
    for i in range(b):
        single = cpg.step(jax.tree.map(lambda x: x[i], state), *(a[i] for a in args))
        for got, want in zip(batched, single):
            if want.dtype == bool:
                np.testing.assert_array_equal(got[i], want)
            else:
                np.testing.assert_allclose(circ(got[i], want), 0.0, atol=1e-5)


def test_load_feedback_holds_a_loaded_limb_at_its_fixed_point(x64):
    """Without the pacemaker pull (K = 0) a limb under load N with sigma N > omega settles where
    omega = sigma N sin(phi - pi duty): phi* = pi duty + arcsin(omega / (sigma N)); an unloaded
    limb runs on at omega; sigma = 0 is the paper's network, bit for bit."""
    sigma, dt = 40.0, 0.002
    load = jnp.array([0.5, 0.0, 0.25, 0.0])
    start = state_of(0.0, [0.5, 0.5, 0.5, 0.5], 0.0)

    def body(s, _):
        return cpg.step(s, dt, OMEGA, GAMMA, GAMMA_B, 0.0, jnp.zeros(4, bool), DUTY, load, sigma), None

    out = jax.lax.scan(body, start, None, length=1000)[0]  # 2 s
    held = np.pi * DUTY + np.arcsin(OMEGA / (sigma * np.array([0.5, 0.25])))
    np.testing.assert_allclose(np.asarray(out.limb)[[0, 2]], held, atol=1e-3)
    assert bool(out.stance[0]) and bool(out.stance[2])
    free = run(start, 1000, dt, coupling=0.0)  # the unloaded limbs as with no feedback at all
    np.testing.assert_array_equal(np.asarray(out.limb)[[1, 3]], np.asarray(free.limb)[[1, 3]])
    off = cpg.step(start, dt, OMEGA, GAMMA, GAMMA_B, 4.0, jnp.zeros(4, bool), DUTY, load, 0.0)
    ref = cpg.step(start, dt, OMEGA, GAMMA, GAMMA_B, 4.0, jnp.zeros(4, bool), DUTY)
    np.testing.assert_array_equal(off.limb, ref.limb)


def test_liftoff_sends_a_support_limb_into_swing_only():
    state = state_of(0.0, [1.0, 0.95 * TWO_PI, 2.0, 2.5], 0.0)  # limb 1 in swing
    lift = jnp.array([True, True, False, False])
    out = cpg.step(state, 0.005, OMEGA, GAMMA, GAMMA_B, 4.0, jnp.zeros(4, bool), DUTY, liftoff=lift)
    ref = cpg.step(state, 0.005, OMEGA, GAMMA, GAMMA_B, 4.0, jnp.zeros(4, bool), DUTY)
    assert float(out.limb[0]) == pytest.approx(TWO_PI * DUTY) and not bool(out.stance[0])
    np.testing.assert_array_equal(out.limb[1:], ref.limb[1:])
