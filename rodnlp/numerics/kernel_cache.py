"""The compiled kernels' disk cache, kept so that it cannot be used against its user.

A shared library is code: loading one runs its constructors with the loader's rights.  The
cache therefore follows the discipline of ssh's ``StrictModes`` and of Python's own bytecode
cache, with a content check on top:

* **Created private**: every folder rodnlp creates is mode 0700 and every file 0600 (the
  libraries 0700), set explicitly whatever the umask.
* **Loaded only from a private chain**: the cache folder (its real path, links resolved) must be
  owned by the current user and writable by no one else; each folder above it must be owned by
  the user or by root and writable by no one else, unless it has the sticky bit (``/tmp``:
  others cannot rename or delete what is in it).  A library and its digest record must be
  regular files (not links) owned by the user and writable by no one else.  Otherwise nothing is
  loaded from that folder or written to it: the kernels run in CasADi's virtual machine (the
  same answers) and a :class:`~rodnlp.errors.PerformanceWarning` says why, once per process.
* **Checked against a digest**: when a library is compiled its SHA-256 is recorded beside it
  (``<library>.sha256``); a library is loaded only if its bytes have that digest.  A truncated
  library (a full disk, a killed copy) or a foreign one is rebuilt over, never loaded: a
  truncated library mapped into the process would die with SIGBUS.

Sharing a cache: between the nodes of one cluster, point ``RODNLP_KERNEL_DIR`` at a folder of
your own (``mkdir -m 700``) on the shared file system and fill it once (``RODNLP_COMPILE=now``).
Between users: do not; each user compiles their own (about 1.3 s of CPU per model variant).
"""

from __future__ import annotations

import hashlib
import os
import pathlib
import stat
import tempfile

from ..private import current_uid, private_dir, unsafe_reason

__all__ = ["unsafe_reason", "private_dir", "verified", "record", "DIGEST_SUFFIX"]

DIGEST_SUFFIX = ".sha256"


def _private_file(fd: int) -> bool:
    st = os.fstat(fd)
    return (stat.S_ISREG(st.st_mode) and st.st_uid == current_uid()
            and not stat.S_IMODE(st.st_mode) & 0o022)


def _read_private(path: pathlib.Path) -> bytes | None:
    """The bytes of ``path`` if it is a regular file (not a link) owned by the user and writable
    by no one else; else None."""
    try:
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NOFOLLOW", 0))
    except OSError:
        return None
    try:
        if not _private_file(fd):
            return None
        with os.fdopen(os.dup(fd), "rb") as f:
            return f.read()
    finally:
        os.close(fd)


def verified(lib: pathlib.Path) -> bool:
    """Whether ``lib`` (in a folder :func:`unsafe_reason` accepted) is a private file whose
    SHA-256 is the one recorded when rodnlp compiled it."""
    want = _read_private(lib.with_name(lib.name + DIGEST_SUFFIX))
    data = _read_private(lib)
    return (want is not None and data is not None
            and hashlib.sha256(data).hexdigest() == want.decode("ascii", "replace").strip())


def record(built: pathlib.Path, lib: pathlib.Path) -> None:
    """Move the freshly compiled ``built`` into place as ``lib`` (mode 0700) and record its
    digest (mode 0600): both written under temporary names and renamed, the library first, so
    a reader sees a library with its digest, or no digest (and rebuilds)."""
    os.chmod(built, 0o700)
    digest = hashlib.sha256(built.read_bytes()).hexdigest()
    fd, tmp = tempfile.mkstemp(dir=lib.parent, prefix=".digest-")   # mode 0600
    try:
        with os.fdopen(fd, "w") as f:
            f.write(digest + "\n")
        os.replace(built, lib)
        os.replace(tmp, lib.with_name(lib.name + DIGEST_SUFFIX))
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
