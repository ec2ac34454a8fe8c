"""The compiled kernels' disk cache cannot be used against its user (rodnlp.numerics.kernel_cache):
a library planted by someone else is never loaded (its constructor, which writes a marker file,
never runs) whether the cache folder is world-writable with the sticky bit (a cluster's scratch
folder), owned by another user, or below such a folder; a cache made under ``umask 000`` is
private all the same; a truncated library is rebuilt (it used to kill every later run with
SIGBUS) and the answers stay bitwise those of CasADi's virtual machine."""

import json
import os
import stat
import subprocess
import sys
import uuid
import warnings

import casadi as ca
import pytest

import rodnlp
from rodnlp.numerics import kernel_cache, kernels

HAVE_CC = rodnlp.kernel_status()["compiler"] is not None
ROOT = hasattr(os, "geteuid") and os.geteuid() == 0
OTHER = 65534                                              # nobody: the other user of the campaign
pytestmark = pytest.mark.skipif(not HAVE_CC, reason="needs a C compiler")

PLANTED = r"""
#include <stdio.h>
__attribute__((constructor)) static void planted(void) {
    FILE *f = fopen("%s", "w"); if (f) { fputs("ran", f); fclose(f); }
}
"""


def _function():
    """A small CasADi function of its own name (so no earlier load in this process is reused)."""
    x = ca.SX.sym("x", 3)
    return ca.Function(f"rodnlp_cache_test_{uuid.uuid4().hex[:8]}", [x], [ca.sin(x) * x[0]])


@pytest.fixture
def fresh(monkeypatch):
    """kernels' process state as new: nothing loaded, the fallback not said yet."""
    monkeypatch.setattr(kernels, "_LOADED", {})
    monkeypatch.setattr(kernels, "_SOURCES", {})
    monkeypatch.setattr(kernels, "_STATE", {"compiled": 0, "loaded": 0, "rebuilt": 0, "fallback": None,
                                            "said": False})
    monkeypatch.delenv("RODNLP_COMPILE", raising=False)


def _genuine_name(f, folder, monkeypatch):
    """The library name rodnlp gives f's kernel (compiled once in a private folder)."""
    monkeypatch.setenv("RODNLP_KERNEL_DIR", str(folder))
    assert kernels.compiled(f) is not f
    (lib,) = folder.glob("*.so")
    kernels._LOADED.clear()
    return lib.name


def _plant(folder, name, marker, owner=None):
    """A library that writes ``marker`` when loaded, under the kernel's own name, with a digest
    record that matches it (an attacker can compute SHA-256 too)."""
    src = folder.parent / f"planted-{uuid.uuid4().hex[:6]}.c"
    src.write_text(PLANTED % marker)
    lib = folder / name
    subprocess.run([kernels.compiler(), "-shared", "-fPIC", str(src), "-o", str(lib)], check=True)
    digest = lib.with_name(lib.name + kernel_cache.DIGEST_SUFFIX)
    import hashlib
    digest.write_text(hashlib.sha256(lib.read_bytes()).hexdigest() + "\n")
    if owner is not None:
        for p in (lib, digest):
            os.chown(p, owner, owner)
    return lib


def _load_from(folder, f, monkeypatch):
    monkeypatch.setenv("RODNLP_KERNEL_DIR", str(folder))
    with warnings.catch_warnings(record=True) as got:
        warnings.simplefilter("always")
        out = kernels.compiled(f)
    return out, [str(w.message) for w in got if issubclass(w.category, rodnlp.PerformanceWarning)]


def test_a_planted_library_in_a_sticky_world_writable_folder_never_runs(tmp_path, fresh, monkeypatch):
    f = _function()
    name = _genuine_name(f, tmp_path / "mine", monkeypatch)
    shared = tmp_path / "scratch"
    shared.mkdir()
    os.chmod(shared, 0o1777)                                # a cluster's scratch folder
    marker = tmp_path / "marker"
    _plant(shared, name, marker, owner=OTHER if ROOT else None)
    out, said = _load_from(shared, f, monkeypatch)
    assert out is f and not marker.exists()
    assert len(said) == 1 and "writable by others" in said[0] and "RODNLP_KERNEL_DIR" in said[0]
    assert "writable by others" in rodnlp.kernel_status()["fallback"]
    assert list(shared.glob("*.so")) == [shared / name]      # nothing of ours written there either


@pytest.mark.skipif(not ROOT, reason="giving a folder to another user needs root")
def test_a_folder_of_another_owner_and_a_folder_below_one_are_refused(tmp_path, fresh, monkeypatch):
    f = _function()
    name = _genuine_name(f, tmp_path / "mine", monkeypatch)
    theirs = tmp_path / "theirs"
    theirs.mkdir(mode=0o755)
    marker = tmp_path / "marker"
    _plant(theirs, name, marker, owner=OTHER)
    os.chown(theirs, OTHER, OTHER)
    out, said = _load_from(theirs, f, monkeypatch)
    assert out is f and not marker.exists() and "owned by" in said[0]
    # the cache below a folder the other user owns: they could swap our folder for theirs
    kernels._STATE["said"] = False
    below = theirs / "kernels"
    below.mkdir(mode=0o700)
    _plant(below, name, marker)                             # even a file of ours: the chain is not
    out, said = _load_from(below, f, monkeypatch)
    assert out is f and not marker.exists() and "a folder above the cache" in said[0]
    # XDG_CACHE_HOME under a shared /tmp-like folder made by the other user
    kernels._STATE["said"] = False
    monkeypatch.delenv("RODNLP_KERNEL_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(theirs / "xdg"))
    assert kernels.compiled(f) is f and not marker.exists()


@pytest.mark.skipif(not ROOT, reason="planting a file of another user needs root")
def test_a_file_of_another_user_in_our_own_private_folder_is_not_loaded(tmp_path, fresh, monkeypatch):
    """The folder is ours and private, the library is not ours (or is a link): rebuilt over,
    never loaded."""
    f = _function()
    mine = tmp_path / "mine"
    name = _genuine_name(f, mine, monkeypatch)
    marker = tmp_path / "marker"
    os.unlink(mine / name)
    _plant(mine, name, marker, owner=OTHER)
    out, said = _load_from(mine, f, monkeypatch)
    assert out is not f and not marker.exists() and not said
    assert rodnlp.kernel_status()["rebuilt"] == 1
    st = os.lstat(mine / name)
    assert st.st_uid == os.geteuid() and stat.S_IMODE(st.st_mode) == 0o700


def test_a_cache_made_under_umask_000_is_private(tmp_path, fresh, monkeypatch):
    f = _function()
    folder = tmp_path / "a" / "b" / "kernels"
    old = os.umask(0)
    try:
        monkeypatch.setenv("RODNLP_KERNEL_DIR", str(folder))
        assert kernels.compiled(f) is not f
    finally:
        os.umask(old)
    for d in (tmp_path / "a", tmp_path / "a" / "b", folder):
        assert stat.S_IMODE(os.stat(d).st_mode) == 0o700, d
    modes = sorted(stat.S_IMODE(os.stat(p).st_mode) for p in folder.iterdir())
    assert modes == [0o600, 0o700]                          # the digest record, the library


def test_an_own_folder_left_world_writable_is_refused_with_what_to_do(tmp_path, fresh, monkeypatch):
    """A cache an older rodnlp made under umask 000: what is in it cannot be trusted."""
    f = _function()
    folder = tmp_path / "old"
    _genuine_name(f, folder, monkeypatch)
    os.chmod(folder, 0o777)
    out, said = _load_from(folder, f, monkeypatch)
    assert out is f and "chmod 700" in said[0]


CODE = ("import json, rodnlp; eq = rodnlp.solve(rodnlp.Scene(cauchy=5.0, psi0=30.0), method='newton', "
        "check_stability=False, error_estimate=False, tol=None, disc=rodnlp.Discretisation(degree=2, intervals=4)); "
        "print(json.dumps([rodnlp.kernel_status(), float(eq.R).hex(), float(eq.y_tip).hex()]))")


def _run(env):
    run = subprocess.run([sys.executable, "-c", CODE], env=env, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, (run.returncode, run.stderr[-2000:])
    return json.loads(run.stdout.strip().splitlines()[-1])


def test_a_truncated_library_is_rebuilt_and_the_answers_are_the_virtual_machines(tmp_path):
    env = dict(os.environ, RODNLP_KERNEL_DIR=str(tmp_path / "k"), RODNLP_COMPILE="now")
    first = _run(env)
    assert first[0]["compiled"] >= 2 and first[0]["fallback"] is None
    for lib in (tmp_path / "k").glob("*.so"):               # a full disk, a killed copy
        data = lib.read_bytes()
        lib.write_bytes(data[: len(data) // 3])
    second = _run(env)                                     # was: "Bus error", rc 135, every run
    assert second[0]["rebuilt"] == first[0]["compiled"] and second[0]["loaded"] == first[0]["compiled"]
    vm = _run(dict(env, RODNLP_COMPILE="0"))
    assert second[1:] == first[1:] == vm[1:]                 # bitwise


def test_rodnlp_compile_is_checked_like_an_argument(monkeypatch):
    monkeypatch.setenv("RODNLP_COMPILE", "maybe")
    with pytest.raises(rodnlp.InputError, match="RODNLP_COMPILE='maybe'"):
        kernels.compile_mode()
    for value, mode in (("NOW", "now"), ("0", "never"), ("off", "never"), (" 1 ", "hot"), ("", "hot")):
        monkeypatch.setenv("RODNLP_COMPILE", value)
        assert kernels.compile_mode() == mode


def test_a_compiler_that_hangs_is_stopped_and_said_in_one_line(tmp_path, fresh, monkeypatch):
    hang = tmp_path / "cc"
    hang.write_text("#!/bin/sh\nsleep 600 &\nsleep 600\n")   # a child keeps the pipes open
    hang.chmod(0o755)
    monkeypatch.setenv("CC", str(hang))
    monkeypatch.setattr(kernels, "COMPILE_TIMEOUT", 1.0)
    f = _function()
    out, said = _load_from(tmp_path / "k", f, monkeypatch)
    assert out is f and len(said) == 1 and "did not finish within 1 s" in said[0]
    assert "\n" not in rodnlp.kernel_status()["fallback"]
