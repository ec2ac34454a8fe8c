"""One writer per output at a time (:class:`OutputLock`)."""

from __future__ import annotations

import hashlib
import os
import pathlib
import tempfile
import threading

from .errors import InputError
from .output import file_id, is_regular_target
from .private import private_dir

__all__ = ["OutputLock"]



class OutputLock:
    """One writer per output at a time: ``with OutputLock(paths, argument):`` holds an exclusive
    lock on each output (a file or a folder) for the time of a run; a second run (another
    process) that names the same output is refused at once, naming the first one's process.
    The lock is a file named by a hash of the output's real path in a private folder of the
    user's (``$XDG_RUNTIME_DIR/rodnlp-locks``, else ``<tmp>/rodnlp-locks-<uid>``, mode 0700,
    checked like the kernel cache), so taking it creates nothing where the outputs go (a run
    refused later leaves no trace there); it is removed when released.  Re-entrant within a
    process (the command line holds its ``--table`` and the sweep it calls takes it again).
    FIFOs and devices are not locked, nor anything where the system has no ``fcntl`` or the
    lock folder is not private.  Runs of different users on one output are not serialised."""

    _held: dict[str, list] = {}                  # lock path -> [file object, count] (this process)
    _guard = threading.Lock()

    def __init__(self, paths, argument: str) -> None:
        self.argument = argument
        self.paths = [os.fspath(p) for p in paths if p is not None]
        self.taken: list[str] = []

    @staticmethod
    def lock_path(path: str) -> str | None:
        """The lock file of the output ``path``, or None where it is not locked."""
        real = os.path.realpath(path)
        if os.path.exists(real) and not os.path.isdir(real) and not is_regular_target(real):
            return None
        runtime = os.environ.get("XDG_RUNTIME_DIR")
        uid = os.geteuid() if hasattr(os, "geteuid") else 0
        folder = (pathlib.Path(runtime) / "rodnlp-locks" if runtime and os.path.isdir(runtime)
                  else pathlib.Path(tempfile.gettempdir()) / f"rodnlp-locks-{uid}")
        if private_dir(folder) is not None:
            return None
        return str(folder / (hashlib.sha256(real.encode("utf-8", "surrogateescape")).hexdigest()[:32] + ".lock"))

    def __enter__(self) -> "OutputLock":
        try:
            import fcntl
        except ImportError:                      # pragma: no cover - not POSIX
            return self
        try:
            for p in self.paths:
                lp = self.lock_path(p)
                if lp is not None and lp not in self.taken:
                    self._take(fcntl, lp, p)
                    self.taken.append(lp)
        except BaseException:
            self.__exit__()
            raise
        return self

    def _take(self, fcntl, lp: str, path: str) -> None:
        with self._guard:
            if lp in self._held:
                self._held[lp][1] += 1
                return
        for _ in range(5):                       # the lock file may be removed between open and flock
            fh = open(lp, "a+")
            try:
                fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
            except OSError:
                fh.seek(0)
                other = fh.read(40).strip() or "?"
                fh.close()
                raise InputError(f"`{self.argument}` {path!r}: another rodnlp run (process {other}) is writing it; "
                                 f"wait for it to finish or choose another `{self.argument}`.",
                                 argument=self.argument) from None
            if file_id(lp) == (os.fstat(fh.fileno()).st_dev, os.fstat(fh.fileno()).st_ino):
                fh.seek(0)
                fh.truncate()
                fh.write(str(os.getpid()))
                fh.flush()
                with self._guard:
                    self._held[lp] = [fh, 1]
                return
            fh.close()                           # removed by its last holder meanwhile: again
        raise InputError(f"`{self.argument}` {path!r}: could not lock it for writing.", argument=self.argument)

    def __exit__(self, *exc) -> None:
        with self._guard:
            for lp in reversed(self.taken):
                entry = self._held.get(lp)
                if entry is None:
                    continue
                entry[1] -= 1
                if entry[1] == 0:
                    del self._held[lp]
                    try:
                        os.unlink(lp)
                    except OSError:
                        pass
                    entry[0].close()
            self.taken = []
