"""The paper's tuning parameters C (eq. 17) as a PyTree, with bounds, scales and a flat [0, 1] view.

    C = [K_P, K_D (per joint), K_PB, K_DB (torso), gamma (per limb), gamma_B (torso), A_t]

Gains are per joint group: with `share_left_right` (default) a left joint and its right mirror
share one value (14 values each for K_P and K_D, over the 25 non-waist joints); otherwise every
non-waist joint has its own (25). The waist joints take the torso gains K_PB, K_DB. Gains move on
a log scale, phases and the twist amplitude on a linear one.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from mjx_infant.config import param, read_file
from mjx_infant.errors import ConfigError
from mjx_infant.model.body import JOINTS, LIMBS

TWO_PI = 2 * math.pi
DEV_GROUPS = ("neck", "trunk", "hips", "arms", "legs")  # stage 1 tunes them in this order


class Params(NamedTuple):
    kp: jax.Array  # (G,) proportional gains per gain group [N m/rad]
    kd: jax.Array  # (G,) derivative gains [N m s/rad]
    kpb: jax.Array  # () torso (waist) proportional gain
    kdb: jax.Array  # () torso derivative gain
    gamma: jax.Array  # (4,) limb phase offsets to the pacemaker [rad], LIMBS order
    gamma_b: jax.Array  # () torso phase offset [rad]
    twist: jax.Array  # () torso twist amplitude A_t [rad]


@dataclass(frozen=True)
class ParamsConfig:
    """Bounds of each parameter, and whether left and right joints share gains."""

    share_left_right: bool = param(True)
    kp_bounds: tuple[float, float] = param((1.0, 80.0))
    kd_bounds: tuple[float, float] = param((0.02, 3.0))
    kpb_bounds: tuple[float, float] = param((1.0, 120.0))
    kdb_bounds: tuple[float, float] = param((0.02, 5.0))
    gamma_bounds: tuple[float, float] = param((0.0, TWO_PI))
    twist_bounds: tuple[float, float] = param((0.0, 0.5))

    def check(self):
        for name in ("kp_bounds", "kd_bounds", "kpb_bounds", "kdb_bounds", "gamma_bounds", "twist_bounds"):
            lo, hi = getattr(self, name)
            if not lo < hi:
                raise ConfigError(f"{name}: lower bound {lo} must be below upper bound {hi}")
            if name in ("kp_bounds", "kd_bounds", "kpb_bounds", "kdb_bounds") and lo <= 0:
                raise ConfigError(f"{name}: gains are log-scaled, so the lower bound must be > 0 (got {lo})")


def _group_name(joint: str, share: bool) -> str:
    return joint[2:] if share and joint[:2] in ("l_", "r_") else joint


@dataclass(frozen=True)
class Space:
    """Static description of the parameter space: group names and bounds, flat-vector layout."""

    config: ParamsConfig
    groups: tuple[str, ...]  # gain group names
    joint_group: np.ndarray  # (28,) gain group of each joint; -1 for the waist (torso gains)

    @property
    def size(self) -> int:
        return 2 * len(self.groups) + 2 + 4 + 1 + 1

    def _bounds(self):
        c, g = self.config, len(self.groups)
        return Params(kp=(c.kp_bounds, True, g), kd=(c.kd_bounds, True, g), kpb=(c.kpb_bounds, True, 0),
                      kdb=(c.kdb_bounds, True, 0), gamma=(c.gamma_bounds, False, 4),
                      gamma_b=(c.gamma_bounds, False, 0), twist=(c.twist_bounds, False, 0))

    def to_unit(self, p: Params) -> jax.Array:
        """Flat (size,) vector in [0, 1]: log-interpolated gains, linear phases and twist."""
        parts = []
        for leaf, ((lo, hi), log, _) in zip(p, self._bounds()):
            leaf = jnp.atleast_1d(leaf)
            parts.append((jnp.log(leaf / lo) / math.log(hi / lo)) if log else (leaf - lo) / (hi - lo))
        return jnp.concatenate(parts)

    def from_unit(self, u: jax.Array) -> Params:
        out, i = [], 0
        for (lo, hi), log, n in self._bounds():
            k = max(n, 1)
            x = u[i:i + k]
            v = lo * jnp.exp(x * math.log(hi / lo)) if log else lo + x * (hi - lo)
            out.append(v if n else v[0])
            i += k
        return Params(*out)

    def group_mask(self, names: tuple[str, ...]) -> np.ndarray:
        """(size,) 0/1 mask of the flat entries that belong to the named parameter groups:
        'gains:<developmental group>' (neck, trunk, hips, arms, legs), 'gamma', 'twist'."""
        mask = np.zeros(self.size)
        g = len(self.groups)
        dev = {jt.name: jt.group for jt in JOINTS}
        for name in names:
            if name.startswith("gains:") and name[6:] in DEV_GROUPS:
                group = name[6:]
                if group == "trunk":
                    mask[2 * g:2 * g + 2] = 1
                for k, gname in enumerate(self.groups):
                    if any(dev[j] == group and _group_name(j, self.config.share_left_right) == gname for j in dev):
                        mask[k] = mask[g + k] = 1
            elif name == "gamma":
                mask[2 * g + 2:2 * g + 7] = 1
            elif name == "twist":
                mask[2 * g + 7] = 1
            else:
                valid = ", ".join([f"gains:{g}" for g in DEV_GROUPS] + ["gamma", "twist"])
                raise ConfigError(f"unknown parameter group {name!r} (valid: {valid})")
        return mask

    def joint_gains(self, p: Params) -> tuple[jax.Array, jax.Array]:
        """(28,) K_P and K_D of every joint in actuator order."""
        waist = self.joint_group < 0
        idx = np.maximum(self.joint_group, 0)
        return (jnp.where(waist, p.kpb, jnp.asarray(p.kp)[idx]), jnp.where(waist, p.kdb, jnp.asarray(p.kd)[idx]))

    def to_json(self, p: Params) -> dict:
        g = dict(zip(self.groups, np.asarray(p.kp).tolist()))
        d = dict(zip(self.groups, np.asarray(p.kd).tolist()))
        return {"kp": g, "kd": d, "kpb": float(p.kpb), "kdb": float(p.kdb),
                "gamma": dict(zip(LIMBS, np.asarray(p.gamma).tolist())),
                "gamma_b": float(p.gamma_b), "twist": float(p.twist)}

    def from_json(self, data: dict, source: str = "<params>") -> Params:
        """Parses `to_json`'s form; every missing or unknown name is an error naming it."""
        def need(mapping, keys, where):
            if not isinstance(mapping, dict):
                raise ConfigError(f"{source}: '{where}' must be a mapping")
            missing, extra = sorted(set(keys) - set(mapping)), sorted(set(mapping) - set(keys))
            if missing or extra:
                raise ConfigError(f"{source}: '{where}' missing {missing} / unknown {extra}")
            return [number(mapping[k], f"{where}.{k}") for k in keys]

        def number(v, key):
            # NaN would pass the bounds check below (every comparison with it is false).
            try:
                finite = not isinstance(v, bool) and isinstance(v, (int, float)) and math.isfinite(v)
            except OverflowError:  # an integer beyond float range
                finite = False
            if not finite:
                raise ConfigError(f"{source}: '{key}' must be a finite number, got {str(v)[:40]}")
            return float(v)

        def num(key):
            return jnp.asarray(number(data[key], key))

        top = ("kp", "kd", "kpb", "kdb", "gamma", "gamma_b", "twist")
        if not isinstance(data, dict) or set(data) != set(top):
            raise ConfigError(f"{source}: expected exactly the keys {list(top)}")
        p = Params(kp=jnp.asarray(need(data["kp"], self.groups, "kp")),
                   kd=jnp.asarray(need(data["kd"], self.groups, "kd")),
                   kpb=num("kpb"), kdb=num("kdb"), gamma=jnp.asarray(need(data["gamma"], LIMBS, "gamma")),
                   gamma_b=num("gamma_b"), twist=num("twist"))
        for name, leaf, ((lo, hi), _, _) in zip(top, p, self._bounds()):
            if np.any(np.asarray(leaf) < lo) or np.any(np.asarray(leaf) > hi):
                raise ConfigError(f"{source}: '{name}' = {np.asarray(leaf).tolist()} outside its bounds [{lo}, {hi}]")
        return p

    def initial(self, path: str) -> Params:
        """A run's starting parameters: the file `path` (`anneal.initial`), or with '' the middle of
        every bound (the same point `optim.development.make` starts from without an x0)."""
        return self.load(path) if path else self.from_unit(np.full(self.size, 0.5, np.float32))

    def load(self, path: str | Path) -> Params:
        return self.from_json(read_file(path, "parameter file", "JSON"), str(path))


def space(config: ParamsConfig = ParamsConfig()) -> Space:
    groups: list[str] = []
    joint_group = []
    for jt in JOINTS:
        if jt.group == "trunk":
            joint_group.append(-1)
            continue
        name = _group_name(jt.name, config.share_left_right)
        if name not in groups:
            groups.append(name)
        joint_group.append(groups.index(name))
    return Space(config=config, groups=tuple(groups), joint_group=np.asarray(joint_group))
