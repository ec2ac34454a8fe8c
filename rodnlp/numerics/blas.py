"""BLAS threads inside rodnlp's calls.

The matrices rodnlp factorises and the eigenvalue problems it solves are small (a few thousand
unknowns, banded); a second OpenBLAS thread only spins.  With OpenBLAS's default (one thread per
core) a sweep with its stability checks cost 11.5 ms of CPU per point on this project's 2-core
machine against 5.6 with one thread (studies/bench_blas_threads.py).  The ``rodnlp`` command sets
one thread before numpy loads; a program that imports rodnlp gets the same inside every public
call through :func:`blas_limited`, and its own BLAS use outside rodnlp's calls is left alone:

* ``RODNLP_BLAS_THREADS=N`` in the environment: N threads inside rodnlp's calls;
* else, if the user set ``OPENBLAS_NUM_THREADS`` or ``OMP_NUM_THREADS``: their choice, untouched;
* else one thread inside rodnlp's calls.

The limit is process-wide (OpenBLAS has one thread count), taken by the first call that enters
and restored when the last one leaves, so threads calling rodnlp at once do not undo each
other's limit.
"""

from __future__ import annotations

import functools
import os
import threading

__all__ = ["blas_limited", "wanted_threads", "blas_threads_setting"]

_lock = threading.Lock()
_depth = 0
_limiter = None
_controller = None


def blas_threads_setting() -> int | None:
    """``RODNLP_BLAS_THREADS`` read and checked: a whole number >= 1, or None when unset."""
    raw = os.environ.get("RODNLP_BLAS_THREADS")
    if raw is None or not raw.strip():
        return None
    n = raw.strip()
    if not n.isdigit() or not 1 <= int(n) <= 1024:
        from ..errors import InputError
        raise InputError(f"RODNLP_BLAS_THREADS={raw!r} in the environment: expected a whole number of threads, "
                         "1 to 1024 (or unset it).", argument="RODNLP_BLAS_THREADS")
    return int(n)


def wanted_threads() -> int | None:
    """BLAS threads inside rodnlp's calls (module docstring); None: leave BLAS alone."""
    n = blas_threads_setting()
    if n is not None:
        return n
    if any(os.environ.get(k) for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS")):
        return None
    return 1


def _enter() -> None:
    global _depth, _limiter, _controller
    n = wanted_threads()                        # a bad RODNLP_BLAS_THREADS is refused before entering
    with _lock:
        _depth += 1
        if _depth > 1:
            return
        if n is None:
            return
        try:
            if _controller is None:
                import scipy.linalg  # noqa: F401  (scipy's own OpenBLAS is loaded before it is looked for)
                from threadpoolctl import ThreadpoolController
                _controller = ThreadpoolController()
            _limiter = _controller.limit(limits=n, user_api="blas")
        except Exception:                       # no threadpoolctl, or a BLAS it cannot drive
            _limiter = None


def _leave() -> None:
    global _depth, _limiter
    with _lock:
        _depth -= 1
        if _depth == 0 and _limiter is not None:
            _limiter.restore_original_limits()
            _limiter = None


def blas_limited(fn):
    """Run ``fn`` with :func:`wanted_threads` BLAS threads (nested calls cost nothing)."""
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        _enter()
        try:
            return fn(*args, **kwargs)
        finally:
            _leave()
    return wrapper
