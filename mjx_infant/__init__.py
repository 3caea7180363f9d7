"""mjx_infant: growing crawling in a simulated infant robot (Tsujita & Masuda) with MuJoCo MJX."""
import ctypes.util as _ctypes_util
import os as _os

# Headless rendering by default (EGL works on CPU-only machines through Mesa); mujoco reads this
# when it is first imported, so it must be set here. An explicit MUJOCO_GL wins. Where there is no
# libEGL (the GPU machine's image), mujoco's import itself fails under "egl", so rendering is off.
if "MUJOCO_GL" not in _os.environ:
    _os.environ["MUJOCO_GL"] = "egl" if _ctypes_util.find_library("EGL") else "disable"

import jax as _jax  # noqa: E402

# Full-precision matmuls: TF32 on GPUs changes dynamics enough to break CPU/GPU comparisons.
_jax.config.update("jax_default_matmul_precision", "highest")

from mjx_infant import _quiet  # noqa: E402,F401  (before anything imports mujoco.mjx)
from mjx_infant.config import ConfigError  # noqa: E402
from mjx_infant.infant import Config, Infant, build, load  # noqa: E402
from mjx_infant.develop import make_run  # noqa: E402
from mjx_infant.rollout import make_rollout  # noqa: E402
from mjx_infant import analysis, gait  # noqa: E402

__all__ = ["Config", "ConfigError", "Infant", "build", "load", "make_rollout", "make_run", "analysis", "gait"]
