"""Private folders: who owns a folder and every folder above it, and who can write them (the
checks of the kernel cache, :mod:`rodnlp.numerics.kernel_cache`, and of the output locks)."""

from __future__ import annotations

import os
import pathlib
import stat

__all__ = ["unsafe_reason", "private_dir", "current_uid"]


def current_uid() -> int | None:
    return os.geteuid() if hasattr(os, "geteuid") else None


def _who(uid: int) -> str:
    try:
        import pwd
        return f"{pwd.getpwuid(uid).pw_name} (uid {uid})"
    except (ImportError, KeyError):
        return f"uid {uid}"


def unsafe_reason(folder: pathlib.Path) -> str | None:
    """Why kernels may not be loaded from (or written to) the existing folder ``folder``, or
    None where it and every folder above it are private enough (the module docstring)."""
    uid = current_uid()
    if uid is None:
        return "this system has no file ownership rodnlp can check"
    real = pathlib.Path(os.path.realpath(folder))
    for i, d in enumerate([real, *real.parents]):
        try:
            st = os.lstat(d)
        except OSError as e:
            return f"{d} cannot be read ({e.strerror})"
        mode = stat.S_IMODE(st.st_mode)
        if i == 0:
            if st.st_uid != uid:
                return f"{d} is owned by {_who(st.st_uid)}, not by you"
            if mode & 0o022:
                return f"{d} is writable by others (mode {mode:04o}; chmod 700 it, or delete it)"
            continue
        if st.st_uid not in (uid, 0):
            return f"{d}, a folder above the cache, is owned by {_who(st.st_uid)}"
        if mode & 0o022 and not mode & stat.S_ISVTX:
            return f"{d}, a folder above the cache, is writable by others (mode {mode:04o})"
    return None


def private_dir(folder: pathlib.Path) -> str | None:
    """Create ``folder`` (and the folders above it that are missing) mode 0700 whatever the
    umask; then :func:`unsafe_reason` of it (None: usable)."""
    folder = pathlib.Path(folder)
    missing = []
    p = folder
    while not p.exists():
        if p.is_symlink():
            return f"{p} is a broken link"
        missing.append(p)
        if p.parent == p:
            break
        p = p.parent
    for d in reversed(missing):
        try:
            os.mkdir(d, 0o700)
        except FileExistsError:
            pass                                  # another process made it: checked below
        except OSError as e:
            return f"{d} cannot be created ({e.strerror})"
        else:
            os.chmod(d, 0o700)
    if not folder.is_dir():
        return f"{folder} is not a folder"
    return unsafe_reason(folder)
