"""Ctrl-C before a job's own stop handler is set (imports, building, compiling). Python raises
KeyboardInterrupt wherever the interpreter happens to be, and inside a callback (jax's gc
callback) it is printed as "Exception ignored" and lost, so the job would run on. `install`
(called by the CLI, which owns its process) remembers the signal as well; `hooks.StopSignal`
then stops the job at its first chunk boundary, after a checkpoint. A KeyboardInterrupt raised
while an extension module initialises (jaxlib's, while jax imports) aborts the process (SIGABRT),
so a Ctrl-C that lands there is delivered again a moment later, until it lands outside one."""
from __future__ import annotations

import importlib.machinery
import os
import signal
import sys
import threading

received: list[int] = []
RETRY_S = 0.05


def _in_extension_init(frame) -> bool:
    """Whether an extension module's import (its create or exec step) is on `frame`'s stack."""
    while frame is not None:
        if frame.f_code.co_name in ("create_module", "exec_module") and \
                isinstance(frame.f_locals.get("self"), importlib.machinery.ExtensionFileLoader):
            return True
        frame = frame.f_back
    return False


def _handle(signum, frame):
    if _in_extension_init(frame):
        retry = threading.Timer(RETRY_S, os.kill, (os.getpid(), signum))
        retry.daemon = True
        retry.start()
        return
    received.append(signum)
    raise KeyboardInterrupt


def _unraisable(hook):
    def quiet(unraisable):
        if not isinstance(unraisable.exc_value, KeyboardInterrupt):  # remembered in `received`
            hook(unraisable)
    return quiet


def forget_unhandled() -> None:
    """Clears CPython's record of a KeyboardInterrupt that left an `exec` of a string (dataclasses
    builds its methods so, while jax imports). Under `python -m` the interpreter would otherwise
    end by killing itself with SIGINT after the CLI had handled the Ctrl-C and returned 130. Every
    `exec` of a string clears that record before it runs; this one only does that."""
    exec("pass")


def install() -> None:
    signal.signal(signal.SIGINT, _handle)
    sys.unraisablehook = _unraisable(sys.unraisablehook)
