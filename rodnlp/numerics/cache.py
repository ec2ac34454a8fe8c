"""Built solvers, kept for reuse: bounded, per thread, clearable.

Building the CasADi functions of a problem costs tens of milliseconds and a sweep, a design or
a sensitivity study solves the same problem hundreds of times, so built problems are kept.
They hold mutable evaluation buffers (:class:`rodnlp.numerics.newton.FastFunction`), so each
thread keeps its own: solving different scenes from several threads at once is safe, and the
answers are those of a serial run (tests/test_threads.py).  Each cache keeps at most
``maxsize`` entries per thread (least recently used dropped first); :func:`clear_caches`
empties every cache of every thread (a thread's entries are released when that thread next
uses the cache, or when it ends).

Nothing else in rodnlp keeps state between calls: a solver's kept factorisations belong to
the call that made them (a sweep keeps its own), so the same call returns the same answer and
the same iteration counts whatever was called before.
"""

from __future__ import annotations

import threading
import weakref
from collections import OrderedDict
from collections.abc import Callable, Hashable

__all__ = ["ThreadCache", "clear_caches", "cache_info"]

_REGISTRY: "weakref.WeakSet[ThreadCache]" = weakref.WeakSet()


class ThreadCache:
    """A bounded LRU cache of built objects, one per thread.

    Parameters
    ----------
    name : str
        Shown by :func:`cache_info`.
    maxsize : int
        Entries kept per thread.
    """

    def __init__(self, name: str, maxsize: int) -> None:
        self.name, self.maxsize = name, maxsize
        self._local = threading.local()
        self._generation = 0
        _REGISTRY.add(self)

    def _entries(self) -> OrderedDict:
        loc = self._local
        if getattr(loc, "generation", None) != self._generation:
            loc.entries, loc.generation = OrderedDict(), self._generation
        return loc.entries

    def get(self, key: Hashable, build: Callable[[], object]):
        """The object cached under ``key`` in this thread, built by ``build()`` if absent."""
        entries = self._entries()
        if key in entries:
            entries.move_to_end(key)
            return entries[key]
        value = build()
        entries[key] = value
        while len(entries) > self.maxsize:
            entries.popitem(last=False)
        return value

    def clear(self) -> None:
        """Forget every entry, in every thread."""
        self._generation += 1
        self._local.__dict__.pop("entries", None)

    def __len__(self) -> int:
        """Entries of the calling thread."""
        return len(self._entries())


def clear_caches() -> None:
    """Empty every cache of built solvers (every thread's) and forget the compiled kernels loaded
    in this process (:func:`rodnlp.numerics.kernels.forget`); the next call builds afresh."""
    from .kernels import forget
    for cache in list(_REGISTRY):
        cache.clear()
    forget()


def cache_info() -> dict:
    """{cache name: (entries of the calling thread, maxsize)}."""
    return {c.name: (len(c), c.maxsize) for c in list(_REGISTRY)}
