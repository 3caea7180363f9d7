"""Imports mujoco.mjx with its optional-backend notice silenced: MJX prints "Failed to import
warp" when the Warp backend is absent, which is expected here (we use MJX's JAX backend)."""
import contextlib
import io

with contextlib.redirect_stdout(io.StringIO()):
    import mujoco.mjx  # noqa: F401
