"""mjx_infant: growing crawling in a simulated infant robot (Tsujita & Masuda) with MuJoCo MJX."""
import jax as _jax

# Full-precision matmuls: TF32 on GPUs changes dynamics enough to break CPU/GPU comparisons.
_jax.config.update("jax_default_matmul_precision", "highest")

from mjx_infant import _quiet  # noqa: E402,F401  (before anything imports mujoco.mjx)
from mjx_infant.config import ConfigError  # noqa: E402
from mjx_infant.infant import Config, Infant, build, load  # noqa: E402

__all__ = ["Config", "ConfigError", "Infant", "build", "load"]
