"""Test helpers shared by the test modules."""

from __future__ import annotations

import signal

import numpy as np


def assert_close(actual, expected, rtol=1e-9, atol=0.0, what="value"):
    """np.allclose with a failure message that prints the largest difference."""
    a = np.asarray(actual)
    e = np.asarray(expected)
    diff = np.abs(a - e)
    tol = atol + rtol * np.abs(e)
    if not np.all(diff <= tol):
        i = np.unravel_index(np.argmax(diff - tol), diff.shape) if diff.ndim else ()
        raise AssertionError(
            f"{what}: largest difference {diff[i]!r} at index {i} "
            f"(actual {a[i]!r}, expected {e[i]!r}, rtol={rtol}, atol={atol})"
        )


def load_study(name: str):
    """Import ``studies/<name>.py`` (a script, not a package module) once per session."""
    import importlib.util
    import sys
    from pathlib import Path

    if name in sys.modules:
        return sys.modules[name]
    path = Path(__file__).resolve().parents[1] / "studies" / f"{name}.py"
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    spec.loader.exec_module(module)
    return module


def default_signals() -> None:
    """``preexec_fn`` of a child process whose signal handling is under test: SIGINT at its default
    disposition, so that Python installs its KeyboardInterrupt handler even when the test run was
    started with SIGINT ignored (a background job of a non-interactive shell)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)
