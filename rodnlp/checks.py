"""The argument checkers: one per kind of value, used by every public function.

Each returns the value in its plain Python form or raises an :class:`~rodnlp.InputError` whose
message names the argument and says what was expected and what came.  What they refuse, so
that no wrong input is accepted silently and none reaches a traceback deep inside numpy or
CasADi:

* :func:`real` -- booleans (``True``, ``np.bool_``), strings and bytes, complex numbers
  (``np.complex128(5+3j)`` would otherwise lose its imaginary part), NaN, infinities unless
  allowed, numbers too large for a float (``10**400``), anything else float() cannot read;
  numpy scalars of any real width (``np.float32(1e-8)``) are accepted;
* :func:`whole` -- the above, and non-integral numbers (``2.5``): a count is an ``int`` or a
  numpy integer;
* :func:`flag` -- anything but ``True``/``False`` (``"no"`` is truthy, so it is refused);
* :func:`reals` -- a string or a mapping where a sequence of numbers is wanted (``"11"``
  would be read character by character), and each element as :func:`real`;
* :func:`choice` -- a value outside the allowed set;
* :func:`arclengths` -- points outside the rod's [0, 1] (nothing is extrapolated);
* :func:`input_text` -- an input file that is a folder, unreadable, not UTF-8 text, or larger
  than :data:`~rodnlp.limits.MAX_INPUT_BYTES` (``/dev/zero`` is refused, not read forever); a
  UTF-8 byte-order mark is accepted.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable, Mapping

import numpy as np

from .errors import InputError

__all__ = ["real", "whole", "flag", "reals", "choice", "interval", "arclengths", "show", "input_text"]


def _fail(name: str, msg: str) -> InputError:
    return InputError(f"`{name}` {msg}", argument=name)


def _is_bool(value: object) -> bool:
    return isinstance(value, (bool, np.bool_))


def show(value: object, width: int = 60) -> str:
    """``repr(value)``, cut to ``width`` characters (a 400-digit integer, a long list)."""
    r = repr(value)
    return r if len(r) <= width else r[: width - 3] + "..."


def interval(lo: float | None, hi: float | None, lo_open: bool, hi_open: bool) -> str:
    """The interval as text, e.g. ``(0, 1]``."""
    lo_s = "-inf" if lo is None else f"{lo:g}"
    hi_s = "inf" if hi is None else f"{hi:g}"
    return f"{'(' if lo_open else '['}{lo_s}, {hi_s}{')' if hi_open else ']'}"


def real(name: str, value: object, *, lo: float | None = None, hi: float | None = None,
         lo_open: bool = False, hi_open: bool = False, finite: bool = True, what: str = "") -> float:
    """``value`` as a float in the interval (bounds None: unbounded), else an InputError."""
    if _is_bool(value):
        raise _fail(name, f"must be a real number, got the boolean {value!r}.")
    if isinstance(value, (str, bytes)):
        raise _fail(name, f"must be a real number, got the string {value!r}.")
    if isinstance(value, numbers.Complex) and not isinstance(value, numbers.Real):
        raise _fail(name, f"must be a real number, got the complex number {value!r}.")
    if isinstance(value, (np.timedelta64, np.datetime64)) or type(value).__module__ == "datetime":
        raise _fail(name, f"must be a real number, got a time {show(value)} (give the number itself).")
    try:
        v = float(value)  # type: ignore[arg-type]
    except OverflowError:
        raise _fail(name, f"is too large for a floating-point number, got {show(value)}.") from None
    except (TypeError, ValueError):
        raise _fail(name, f"must be a real number, got {show(value)}.") from None
    if math.isnan(v):
        raise _fail(name, "must be a number, got NaN.")
    if finite and math.isinf(v):
        raise _fail(name, f"must be finite, got {v!r}.")
    bad_lo = lo is not None and (v <= lo if lo_open else v < lo)
    bad_hi = hi is not None and (v >= hi if hi_open else v > hi)
    if bad_lo or bad_hi:
        extra = f" ({what})" if what else ""
        raise _fail(name, f"must lie in {interval(lo, hi, lo_open, hi_open)}{extra}, got {show(value)}.")
    return v


def whole(name: str, value: object, *, lo: int | None = None, hi: int | None = None, what: str = "") -> int:
    """``value`` as an int in [lo, hi], else an InputError (``2.5``, ``3.0`` and ``True`` are
    refused: a count is a whole number)."""
    if _is_bool(value) or not isinstance(value, numbers.Integral):
        raise _fail(name, f"must be a whole number{_range(lo, hi)}, got {show(value)}.")
    v = int(value)
    if (lo is not None and v < lo) or (hi is not None and v > hi):
        extra = f" ({what})" if what else ""
        raise _fail(name, f"must be a whole number{_range(lo, hi)}{extra}, got {v}.")
    return v


def _range(lo, hi) -> str:
    if lo is None and hi is None:
        return ""
    if hi is None:
        return f" >= {lo}"
    if lo is None:
        return f" <= {hi}"
    return f" in [{lo}, {hi}]"


def flag(name: str, value: object) -> bool:
    """``value`` as a bool; anything but True/False (or a numpy bool) is an InputError."""
    if not _is_bool(value):
        raise _fail(name, f"must be True or False, got {show(value)}.")
    return bool(value)


def reals(name: str, value: object, *, n: int | None = None, nonempty: bool = True, **bounds) -> list[float]:
    """``value`` as a list of floats (each checked by :func:`real` with ``bounds``); a string,
    bytes or a mapping is refused, as is a length other than ``n`` when given."""
    if isinstance(value, (str, bytes, Mapping)) or not isinstance(value, Iterable):
        want = f"{n} number(s)" if n is not None else "numbers"
        raise _fail(name, f"must be a list of {want}, got {show(value)}.")
    try:
        out = [real(f"{name}[{i}]", v, **bounds) for i, v in enumerate(value)]
    except InputError as e:
        e.argument = name                   # the message names the element, the argument the list
        raise
    if n is not None and len(out) != n:
        raise _fail(name, f"must hold {n} number(s), got {len(out)}.")
    if nonempty and not out:
        raise _fail(name, "must hold at least one number, got none.")
    return out


def choice(name: str, value: object, allowed: Iterable) -> object:
    """``value`` if it is one of ``allowed``, else an InputError listing them."""
    allowed = tuple(allowed)
    try:
        ok = value in allowed
    except (TypeError, ValueError):         # an unhashable or array-like value
        ok = False
    if not ok or _is_bool(value) and not any(_is_bool(a) for a in allowed):
        raise _fail(name, f"must be one of {', '.join(map(repr, allowed))}, got {show(value)}.")
    return value


def arclengths(name: str, s: object, default=None):
    """Arclengths along the rod as a 1-D float array: None gives ``default``; an int is a
    number of equally spaced points (at least 2); a float is one arclength; a sequence is
    checked to lie in [0, 1] (a point outside the rod would be extrapolated)."""
    from .limits import MAX_POINTS
    if s is None:
        s = default
    if isinstance(s, numbers.Integral) and not _is_bool(s):
        return np.linspace(0.0, 1.0, whole(name, s, lo=2, hi=MAX_POINTS, what="a number of points"))
    if isinstance(s, numbers.Number) or _is_bool(s):
        return np.array([real(name, s, lo=0.0, hi=1.0, what="an arclength")])
    try:
        out = np.asarray(s, dtype=float)
    except (TypeError, ValueError):
        raise _fail(name, f"must be arclengths in [0, 1] or a number of points, got {show(s)}.") from None
    if out.ndim != 1 or not out.size or not np.all(np.isfinite(out)) or np.any(out < 0) or np.any(out > 1):
        raise _fail(name, "must be a 1-D array of arclengths in [0, 1] (the rod; nothing is extrapolated).")
    return out


INPUT_WAIT = 5.0
"""Seconds an input that is a pipe or a device (a FIFO, ``<(command)``) may stay silent before
it is refused: a FIFO nobody writes to is never waited on forever."""


def _read_input(p: str, limit: int) -> bytes:
    """At most ``limit`` bytes of the file ``p``; a pipe or device is read without blocking,
    each wait for data bounded by :data:`INPUT_WAIT` (TimeoutError)."""
    import os
    import select
    import stat
    import time
    if stat.S_ISREG(os.stat(p).st_mode) or not hasattr(os, "O_NONBLOCK"):
        with open(p, "rb") as fh:
            return fh.read(limit)
    fd = os.open(p, os.O_RDONLY | os.O_NONBLOCK)    # a FIFO with no writer opens at once
    try:
        chunks, n = [], 0
        while n < limit:
            ready, _, _ = select.select([fd], [], [], INPUT_WAIT)
            if not ready:
                raise TimeoutError
            try:
                b = os.read(fd, min(1 << 16, limit - n))
            except BlockingIOError:
                time.sleep(0.01)
                continue
            if not b:
                break                                # the writer closed: the end
            chunks.append(b)
            n += len(b)
        return b"".join(chunks)
    finally:
        os.close(fd)


def input_text(path: object, what: str, argument: str) -> str:
    """The text of the input file ``path`` (``what``: "study", "measurements", ...) read at
    most :data:`~rodnlp.limits.MAX_INPUT_BYTES` at a time, without a leading byte-order mark;
    an InputError naming the file otherwise."""
    import os

    from .limits import MAX_INPUT_BYTES
    if not isinstance(path, (str, os.PathLike)):
        raise _fail(argument, f"must be a file path, got {show(path)}.")
    p = os.fspath(path)
    if os.path.isdir(p):
        raise InputError(f"the {what} file {p!r} is a folder.", argument=argument)
    try:
        data = _read_input(p, MAX_INPUT_BYTES + 1)
    except TimeoutError:                     # (an OSError: first)
        raise InputError(f"the {what} file {p!r} is a pipe or a device that sent nothing for "
                         f"{INPUT_WAIT:g} s; give a plain file (or start the writer first).", argument=argument) from None
    except OSError as e:
        raise InputError(f"cannot read the {what} file {p!r}: {e.strerror or e}.", argument=argument) from None
    from .output import INPUTS, file_id
    seen = INPUTS.get()
    if seen is not None and (fid := file_id(p)) is not None:
        seen.add(fid)
    if len(data) > MAX_INPUT_BYTES:
        raise InputError(f"the {what} file {p!r} is larger than {MAX_INPUT_BYTES // 2 ** 20} MiB (or endless); "
                         "is it the right file?", argument=argument)
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        raise InputError(f"the {what} file {p!r} is not UTF-8 text (byte {e.start}).", argument=argument) from None
