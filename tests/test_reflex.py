"""The hand reflex (`control/reflex.py`): activation, the asymmetric torques and crossed inhibition."""
import jax.numpy as jnp
import numpy as np

from mjx_infant import experiment
from mjx_infant.control import reflex, targets

DT = 0.01


def knobs(crossed: bool):
    cfg = experiment.load(None, [f"reflex.crossed={'true' if crossed else 'false'}"])
    return experiment.controller(cfg)


def test_touchdown_fires_and_decays():
    g = knobs(False)
    r, lift = reflex.update(jnp.zeros(2), jnp.array([True, False]), jnp.zeros(2), DT, g)
    np.testing.assert_allclose(r, [1.0, 0.0])
    r, lift = reflex.update(r, jnp.array([False, False]), jnp.zeros(2), DT, g)
    assert not np.any(lift)
    np.testing.assert_allclose(r, [np.exp(-DT / float(g.reflex_tau)), 0.0], rtol=1e-6)


def test_in_phase_hands_cancel_without_crossed_inhibition():
    """Both hands landing together: both fire, and each elbow gets g_flex - g_ext."""
    g = knobs(False)
    r, lift = reflex.update(jnp.zeros(2), jnp.array([True, True]), jnp.array([30.0, 31.0]), DT, g)
    np.testing.assert_allclose(r, [1.0, 1.0])
    assert not np.any(lift)
    body = experiment.build(experiment.load(None))
    tmap = targets.make_targets(body.body, body.posture)
    torque = np.asarray(reflex.torque(tmap, r, g))[np.asarray(tmap.elbows)]
    np.testing.assert_allclose(torque, float(g.reflex_flexor - g.reflex_extensor), rtol=1e-6)


def test_crossed_inhibition_lets_one_hand_take_the_support():
    g = knobs(True)
    # two hands landing in one step: only the more loaded fires
    r, lift = reflex.update(jnp.zeros(2), jnp.array([True, True]), jnp.array([30.0, 31.0]), DT, g)
    np.testing.assert_allclose(r, [0.0, 1.0])
    np.testing.assert_array_equal(lift, [True, False])  # and sends the other arm into swing
    # the other hand lands while that reflex is active: inhibited
    r2, _ = reflex.update(r, jnp.array([True, False]), jnp.array([40.0, 0.0]), DT, g)
    assert float(r2[0]) == 0.0 and 0.9 < float(r2[1]) < 1.0
    # once the active reflex has decayed below 1/2, the other hand's touch-down fires again
    quiet = jnp.array([0.0, 0.4])
    r3, _ = reflex.update(quiet, jnp.array([True, False]), jnp.array([40.0, 0.0]), DT, g)
    assert float(r3[0]) == 1.0
