"""Modules imported on first use.

``import pandas`` costs about 0.16 s of CPU, 40 % of importing rodnlp, and a one-point
``rodnlp solve`` never touches it; so the modules that build tables take ``pd`` from here.
The proxy imports the real module on the first attribute access (``pd.DataFrame``) and is
indistinguishable from it afterwards.
"""

from __future__ import annotations

import importlib
import types

__all__ = ["LazyModule", "pandas", "scipy_optimize", "scipy_stats"]


class LazyModule(types.ModuleType):
    """A stand-in for the module ``name`` that imports it on first attribute access."""

    def __init__(self, name: str) -> None:
        super().__init__(name)
        self._lazy_target = None

    def _load(self) -> types.ModuleType:
        if self._lazy_target is None:
            self._lazy_target = importlib.import_module(self.__name__)
        return self._lazy_target

    def __getattr__(self, attr: str):
        return getattr(self._load(), attr)

    def __dir__(self):
        return dir(self._load())


pandas = LazyModule("pandas")
"""pandas, imported when first used."""
scipy_optimize = LazyModule("scipy.optimize")
"""scipy.optimize (0.1 s), imported when first used."""
scipy_stats = LazyModule("scipy.stats")
"""scipy.stats (0.3 s: its distributions), imported when first used."""
