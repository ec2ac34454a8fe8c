"""Compiled kernels: CasADi functions generated as C, compiled once by the system's C compiler
and kept on disk, so the next process loads them in milliseconds.

The hot path of every solve evaluates one collocation interval's residual (and its Jacobian
blocks) over the whole mesh.  CasADi's virtual machine does that in about 85 us (residual G) and
260 us (residual and Jacobian, densified) on the default mesh; the same functions generated as C
and compiled with ``-O2`` take 40 us and 70 us, most of it the copies around the call and the
scatter of the Jacobian's nonzeros into dense blocks (``studies/bench_kernels.py``).  The
kernels are of **one interval** (they depend on the model variant and the collocation degree,
not on the number of intervals), mapped over the mesh by CasADi: a refined mesh needs no new
compilation.  The generated C does the virtual machine's operations in the same order, and is
compiled without fused multiply-adds: the results are bitwise the same (tested).

When: a problem's kernels are loaded when it is built if they are on disk; otherwise they are
compiled once the problem is hot (:data:`HOT` Jacobian evaluations in this process: a long
sweep, a design), since compiling a variant costs about 1.3 s of CPU and saves about 0.25 ms
per Newton factorisation.  ``RODNLP_COMPILE=now`` compiles at once (to fill the cache before a
cluster run, say); ``RODNLP_COMPILE=0`` never.

Cache: ``$RODNLP_KERNEL_DIR``, else ``$XDG_CACHE_HOME/rodnlp/kernels``, else
``~/.cache/rodnlp/kernels``; one shared library per kernel, named by the SHA-256 of its C
source, the compiler, its flags and CasADi's version (a changed model is a new file; stale
files are never loaded; the directory may be deleted at any time).  A library is written under
a temporary name and renamed into place, so processes compiling the same kernel at once (Dask
workers, say) are safe.  The cache is private and checked before anything in it is loaded (who
owns it, who can write it, whether a library is the one rodnlp compiled):
:mod:`rodnlp.numerics.kernel_cache`.

Where there is no C compiler (``$CC``, else ``cc``, ``gcc`` or ``clang`` on the PATH), or
compiling fails, the kernels stay CasADi's own functions on its virtual machine (the same
answers) and a :class:`~rodnlp.errors.PerformanceWarning` says so once per process.
"""

from __future__ import annotations

import hashlib
import os
import pathlib
import shutil
import signal
import subprocess
import tempfile
import threading

import casadi as ca
import numpy as np

from ..errors import InputError, PerformanceWarning, warn
from . import kernel_cache

__all__ = ["compiled", "kernel_status", "cache_dir", "compiler", "forget", "FLAGS", "CollocationKernels", "FastFunction"]

FLAGS = ("-O2", "-ffp-contract=off", "-fPIC", "-shared")
"""Compiler flags: -O2 (-O3 -march=native was no faster on these kernels, and is not portable
between the machines a cache directory may be shared by); no fused multiply-adds, so that the
compiled arithmetic is the virtual machine's, operation for operation (bitwise the same
results)."""
HOT = 200
"""Jacobian evaluations of one problem in a process after which its kernels are compiled (if
they are not on disk already: then they are loaded at once).  Compiling one variant's two
kernels costs about 1.3 s of CPU once per machine and saves about 0.25 ms per factorisation
and 45 us per residual: a short script or a single solve never pays for a compilation, a long
sweep or design (and every later process) gets the compiled kernels."""
COMPILE_TIMEOUT = 60.0
"""Seconds one compilation may take (it takes about 1 s) before the compiler is stopped and the
kernel falls back to the virtual machine, saying so."""
COMPILE_CHOICES = {"1": "hot", "on": "hot", "hot": "hot", "yes": "hot", "true": "hot", "now": "now",
                   "0": "never", "off": "never", "no": "never", "false": "never", "never": "never"}
"""The values ``RODNLP_COMPILE`` may take (any case); unset means ``hot``."""

_LOCK = threading.Lock()
_LOADED: dict[str, ca.Function] = {}       # key -> the loaded external, once per process
_SOURCES: dict[tuple, tuple[str, str]] = {}  # (memo, compiler) -> (C source, key)
_STATE = {"compiled": 0, "loaded": 0, "rebuilt": 0, "fallback": None, "said": False}


def cache_dir() -> pathlib.Path:
    """The directory of the compiled kernels (see the module docstring)."""
    env = os.environ.get("RODNLP_KERNEL_DIR")
    if env:
        return pathlib.Path(env)
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return pathlib.Path(base) / "rodnlp" / "kernels"


def compiler() -> str | None:
    """The C compiler the kernels are compiled with: ``$CC``, else cc, gcc or clang on the PATH."""
    cc = os.environ.get("CC")
    if cc:
        return shutil.which(cc)
    return shutil.which("cc") or shutil.which("gcc") or shutil.which("clang")


def compile_mode() -> str:
    """``RODNLP_COMPILE`` read and checked: "hot" (the default), "now" or "never"."""
    raw = os.environ.get("RODNLP_COMPILE")
    if raw is None or not raw.strip():
        return "hot"
    mode = COMPILE_CHOICES.get(raw.strip().lower())
    if mode is None:
        raise InputError(f"RODNLP_COMPILE={raw!r} in the environment: expected now, hot (or 1, on) "
                         "or never (or 0, off)", argument="RODNLP_COMPILE")
    return mode


def _enabled() -> bool:
    return compile_mode() != "never"


def _fall_back(reason: str, advice: str = "Install a C compiler (cc) for the compiled kernels.") -> None:
    _STATE["fallback"] = reason
    if not _STATE["said"]:
        _STATE["said"] = True
        warn(f"rodnlp runs its collocation kernels in CasADi's virtual machine ({reason}): the "
             f"same answers, a Newton step about 15 % slower.  {advice}", PerformanceWarning)


def compiled(f: ca.Function, *, build: bool = True, memo: tuple | None = None) -> ca.Function:
    """``f`` generated as C, compiled and loaded; ``f`` itself where kernels are not compiled
    (see the module docstring), or where its library is not on disk yet and ``build`` is False.
    ``memo``: a key that fixes ``f`` within this process (its C source is generated once per
    key).  Thread-safe."""
    if not _enabled():
        _STATE["fallback"] = "RODNLP_COMPILE=0"
        return f
    cc = compiler()
    if cc is None:
        _fall_back("no C compiler found")
        return f
    name = f.name()
    with _LOCK:
        if memo is None or (memo, cc) not in _SOURCES:
            gen = ca.CodeGenerator(name + ".c", {"with_header": False})
            gen.add(f)
            src = gen.dump()
            key = hashlib.sha256("\n".join([src, cc, " ".join(FLAGS), ca.__version__]).encode()).hexdigest()[:24]
            if memo is not None:
                _SOURCES[(memo, cc)] = (src, key)
        else:
            src, key = _SOURCES[(memo, cc)]
        if key in _LOADED:
            return _LOADED[key]
        folder = cache_dir()
        unsafe = kernel_cache.private_dir(folder) if build else (
            kernel_cache.unsafe_reason(folder) if folder.is_dir() else "")
        if unsafe == "":                          # no cache folder yet, and none to be made now
            return f
        if unsafe is not None:
            _fall_back(f"nothing is loaded from a kernel cache others can write: {unsafe}",
                       "Set RODNLP_KERNEL_DIR to a folder only you can write (rodnlp makes it mode 0700).")
            return f
        lib = pathlib.Path(os.path.realpath(folder)) / f"{name}-{key}.so"
        try:
            if not kernel_cache.verified(lib):
                if not build:
                    return f
                if lib.exists():
                    _STATE["rebuilt"] += 1        # truncated, or not the library rodnlp compiled
                _build(cc, name, src, lib)
                _STATE["compiled"] += 1
            out = ca.external(name, str(lib))
        except (OSError, RuntimeError, subprocess.SubprocessError) as e:
            msg = str(e).strip()
            _fall_back(f"compiling {name} failed: {msg.splitlines()[-1] if msg else repr(e)}")
            return f
        _STATE["loaded"] += 1
        _STATE["fallback"] = None
        _LOADED[key] = out
        return out


def _build(cc: str, name: str, src: str, lib: pathlib.Path) -> None:
    with tempfile.TemporaryDirectory(dir=lib.parent, prefix=".build-") as tmp:   # mode 0700
        c_file = pathlib.Path(tmp) / f"{name}.c"
        c_file.write_text(src)
        out = pathlib.Path(tmp) / lib.name
        _run_compiler([cc, *FLAGS, str(c_file), "-o", str(out)])
        kernel_cache.record(out, lib)


def _run_compiler(cmd: list[str]) -> None:
    """Run the compiler in its own process group; stop all of it after :data:`COMPILE_TIMEOUT`
    seconds (a compiler's children keep its pipes open: killing the parent alone would hang)."""
    proc = subprocess.Popen(cmd, stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                            text=True, start_new_session=True)
    try:
        out, _ = proc.communicate(timeout=COMPILE_TIMEOUT)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise RuntimeError(f"{cmd[0]} did not finish within {COMPILE_TIMEOUT:g} s and was stopped") from None
    if proc.returncode != 0:
        last = (out or "").strip().splitlines()
        raise RuntimeError(f"{cmd[0]} exited with {proc.returncode}: {last[-1][:300] if last else 'no output'}")


def forget() -> None:
    """Forget the kernels loaded and the C sources generated in this process (the libraries stay
    on disk; the next problem built loads them again, checked again).  Part of
    :func:`rodnlp.clear_caches`."""
    with _LOCK:
        _LOADED.clear()
        _SOURCES.clear()


def kernel_status() -> dict:
    """What this process did: ``compiler``, ``cache`` (the directory), ``compiled`` (kernels
    compiled here), ``rebuilt`` (of those, how many replaced a library that failed its digest
    check), ``loaded`` (kernels in use) and ``fallback`` (why the virtual machine is used, or
    None)."""
    return {"compiler": compiler(), "cache": str(cache_dir()), "compiled": _STATE["compiled"],
            "rebuilt": _STATE["rebuilt"], "loaded": _STATE["loaded"], "fallback": _STATE["fallback"]}


class FastFunction:
    """Evaluate a CasADi Function into preallocated numpy arrays (no DM round trip).

    Converting DM outputs with ``.full()`` cost more than the whole Newton step here
    (6 ms of 10 at N = 24, d = 5); the Function buffer API writes straight into numpy
    memory.  Outputs are densified; each result array has the transposed (C-order) shape
    of the column-major CasADi matrix, i.e. ``(ncol, nrow)``.  The arrays are reused by
    the next call: copy what must outlive it.
    """

    def __init__(self, f: ca.Function) -> None:
        ins = f.mx_in()
        outs = [ca.densify(o) for o in f.call(ins)]
        self.f = ca.Function(f.name() + "_dense", ins, outs)
        self.buf, self.trigger = self.f.buffer()
        self.args = [np.zeros(self.f.size_in(i)[::-1]) for i in range(self.f.n_in())]
        self.res = [np.zeros(self.f.size_out(i)[::-1]) for i in range(self.f.n_out())]
        for i, a in enumerate(self.args):
            self.buf.set_arg(i, memoryview(a))
        for i, r in enumerate(self.res):
            self.buf.set_res(i, memoryview(r))

    def __call__(self, *args) -> list[np.ndarray]:
        for dst, a in zip(self.args, args):
            dst[...] = np.reshape(a, dst.shape)
        self.trigger()
        return self.res


class CollocationKernels:
    """The collocation residual G(w, p) of a transcription and every interval's Jacobian
    blocks, evaluated by kernels of one interval (:func:`compiled`) mapped over the mesh.

    ``G(w, p)`` returns ``[g]`` with g of shape (1, n_w), the rows of
    :attr:`rodnlp.numerics.collocation.Transcription.G` (root conditions, per interval its d n
    collocation and n continuity equations, the free end, the spring); ``jacobians(X, Z, P)``
    returns (R (N, d n), J_X (N, d n, n), J_Z (N, d n, d n)), the interval residuals and their
    derivatives with respect to the node and the stage states.  The arrays are reused by the
    next call (copy what must outlive it); one object serves one thread.
    """

    def __init__(self, tr, *, compile_after: int | None | str = "hot") -> None:
        d, N, n = tr.disc.degree, tr.disc.intervals, tr.variant.n_state
        self.tr, self.d, self.N, self.n = tr, d, N, n
        x, z = ca.SX.sym("x", n), ca.SX.sym("z", d * n)
        h, pk = ca.SX.sym("h"), ca.SX.sym("pk", tr.collocation.size1_in(3))
        R = tr.collocation(x, z, h, pk)
        JX, JZ = ca.jacobian(R, x), ca.jacobian(R, z)
        # the residual of one interval as it stands in G: its d n collocation equations, then
        # continuity into the next node, X_next - jump * sum_r D_r X_r (jump: a graded rod's
        # continuity factors, 1 elsewhere)
        blk, nxt, jk = ca.SX.sym("blk", (d + 1) * n), ca.SX.sym("next", n), ca.SX.sym("jump", n)
        Xk = [blk[r * n:(r + 1) * n] for r in range(d + 1)]
        cont = nxt - jk * sum(float(tr.D[r]) * Xk[r] for r in range(d + 1))
        tag = f"{tr.variant.name.replace('+', '_')}_d{d}"
        res = ca.Function(f"rodnlp_interval_residual_{tag}", [blk, nxt, h, pk, jk],
                          [ca.vertcat(tr.collocation(blk[:n], blk[n:], h, pk), cont)])
        jac = ca.Function(f"rodnlp_interval_jacobian_{tag}", [x, z, h, pk], [R, JX.nz[:], JZ.nz[:]])
        if compile_after == "hot":
            compile_after = 0 if compile_mode() == "now" else HOT
        self._vm, self._memo = (res, jac), (tr.variant, d)
        self._after, self._calls = compile_after, 0
        self.compiled = False
        """Whether the kernels are compiled (else CasADi's virtual machine evaluates them)."""
        self._use(compile_after is not None and compile_after <= 0)
        dn = d * n
        rx, cx = (np.asarray(i) for i in JX.sparsity().get_triplet())
        rz, cz = (np.asarray(i) for i in JZ.sparsity().get_triplet())
        k = np.arange(N)[:, None]
        # J_X is kept as (N, n, d n) and returned transposed, the memory layout of CasADi's
        # column-major output that the condensation always had: the rounding of its products
        # depends on it, and so (in the last bits) every solve
        self._ix = (k * dn * n + cx * dn + rx).ravel()
        self._iz = (k * dn * dn + rz * dn + cz).ravel()
        self._JX, self._JZ = np.zeros((N, n, dn)), np.zeros((N, dn, dn))
        self.h = tr.h.reshape(N, 1)
        self._free_end = tr.variant.layout.free_end
        self._g, self._next = np.zeros((1, tr.n_w)), np.zeros((N, n))
        self._m = N * (d + 1) * n
        self._root = FastFunction(tr.root)
        self._n_root = tr.n_root
        self._p: np.ndarray | None = None          # the last p, its interval parameters and jumps
        self._P = self._jump = None

    def interval_params(self, p: np.ndarray):
        """(each interval's local parameters (N, 6), continuity factors (N, n): ones for an
        ungraded rod) of the parameter vector p, kept while p is unchanged (read-only)."""
        p = np.asarray(p, float)
        if self._p is None or self._p.shape != p.shape or self._p.tobytes() != p.tobytes():
            tr = self.tr
            self._p = p.copy()
            self._P = tr.interval_params(self._p)
            self._jump = tr.jumps(self._p) if tr.segments > 1 else np.ones((self.N, self.n))
        return self._P, self._jump

    def _use(self, build: bool) -> None:
        """The compiled kernels if they are on disk (or ``build``: compile them), else the
        virtual machine's."""
        res, jac = self._vm
        if self._after is None:
            kres, kjac = res, jac
        else:
            kres = compiled(res, build=build, memo=self._memo + ("residual",))
            kjac = compiled(jac, build=build, memo=self._memo + ("jacobian",))
        self.compiled = kres is not res and kjac is not jac
        if not self.compiled:
            kres, kjac = res, jac
        self.residuals = FastFunction(kres.map(self.N, "serial"))
        self._jac = FastFunction(kjac.map(self.N, "serial"))

    def jacobians(self, X: np.ndarray, Z: np.ndarray, P: np.ndarray):
        """(R, J_X, J_Z) of every interval at node states X (N, n), stage states Z (N, d n) and
        interval parameters P (N, 6)."""
        if not self.compiled and self._after is not None:
            self._calls += 1
            if self._calls == self._after:       # a hot problem: compile its kernels now
                self._use(True)
        R, jx, jz = self._jac(X, Z, self.h, P)
        np.put(self._JX, self._ix, jx)
        np.put(self._JZ, self._iz, jz)
        return R, self._JX.transpose(0, 2, 1), self._JZ

    def G(self, w: np.ndarray, p: np.ndarray) -> list[np.ndarray]:
        """[g], the residual of the whole collocation system, shape (1, n_w)."""
        d, N, n, m = self.d, self.N, self.n, self._m
        w = np.asarray(w, float).ravel()
        P, jump = self.interval_params(p)
        blocks = w[:m].reshape(N, (d + 1) * n)
        nexts = self._next                            # X_{k+1}: the next interval's node, the tip last
        nexts[:-1] = blocks[1:, :n]
        nexts[-1] = w[m:m + n]
        G_int = self.residuals(blocks, nexts, self.h, P, jump)[0]
        root = self._root(w[:n], w[-1] if self.tr.variant.spring else 0.0, P[0])[0].ravel()
        g = self._g[0]
        nr = self._n_root
        g[:nr] = root[:nr]
        g[nr:nr + m] = G_int.ravel()
        g[nr + m:nr + m + self._free_end] = w[m:m + self._free_end]
        if self.tr.variant.spring:
            g[-1] = root[nr]
        return [self._g]

