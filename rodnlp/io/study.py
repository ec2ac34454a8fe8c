"""Parameter studies at scale: one sweep per task of a study file (:mod:`.study_file`), run on Dask.

Each task (one grid point) is one continuation sweep, run in one worker process; tasks run
in parallel on a Dask cluster (a local one by default).  The results folder holds:

* ``manifest.json`` -- the study (tasks, points, the file's text), written once;
* ``parts/task_<id>.csv`` -- one finished task, written to a temporary file unique to the
  writing process and thread and renamed (a part is whole or absent; :func:`rodnlp.output.write_bytes`);
* ``done.jsonl`` -- one line appended per finished task with what proves its part whole:
  row count, columns, SHA-256;
* ``failed/task_<id>.json`` -- a failed task with its error;
* ``.lock`` -- held while a run uses the folder (one run per folder at a time).

Running again on the same folder resumes: every part recorded as done is checked against its
record (a truncated, edited, swapped or foreign part fails the checksum and is re-run, and
the run says so), stale temporary files are removed, and only what is missing or damaged
runs.  ``collect`` joins the verified parts and reports any it had to leave out.
"""

from __future__ import annotations

import contextlib
import hashlib
import io
import json
import os
import re
import signal
import sys
import time

import numpy as np

from ..errors import InputError, RodnlpError
from ..lazy import pandas as pd
from ..model.scene import specimen
from ..numerics.collocation import Discretisation
from ..options import ContinuationOptions, Options
from ..output import TEMP_MARK, write_bytes
from ..targets import check_folder_target
from .study_file import Study, task_scene

__all__ = ["run_study", "local_cluster", "WORKER_CONFIG", "collect", "run_task", "SCHEDULER_PATTERN"]

SCHEDULER_PATTERN = r"(tcp|tls|ucx|inproc)://[A-Za-z0-9_.\-\[\]:]+:\d{1,5}"
"""Accepted Dask scheduler addresses, e.g. ``tcp://host:8786``."""
_PART = re.compile(r"task_(\d+)\.csv")


# ---------------------------------------------------------------------------
# One task (runs in a worker process)
# ---------------------------------------------------------------------------
def _sha256(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def task_spec(study: Study, fields: dict) -> str:
    """What produces a task's part -- its scene, the sweep, the kept columns, the mesh, the
    version of rodnlp -- as a SHA-256 of canonical JSON.  Each finished part's record carries it, so a folder knows which
    study made every part even when its manifest is lost, and a study file changed only in its
    comments or layout is still the same study."""
    from .. import version
    what = {"fields": fields, "kind": study.kind, "points": [float(x) for x in study.points],
            "columns": list(study.columns) if study.columns else None, "disc": study.disc,
            "rodnlp_version": version.VERSION}        # another version's parts are never mixed in
    if study.snap_time is not None:            # (absent otherwise: the fingerprints of older folders hold)
        what["snap_time"] = study.snap_time
    return _sha256(json.dumps(what, sort_keys=True, default=str).encode())


def _special_row(sp) -> dict:
    """A sweep's special point as a JSON record (its kind, where, bracket, status, note)."""
    import math
    return {"kind": str(sp.kind), "param": sp.param, "value": sp.value, "lo": sp.lo, "hi": sp.hi,
            "branch": sp.branch, "status": str(sp.status),
            "precision": sp.precision if math.isfinite(sp.precision) else None, "note": sp.note}


def run_task(task_id: str, fields: dict, kind: str, points: tuple, columns, disc: dict,
             outdir: str, snap_time: float | None = None) -> dict:
    """Run one sweep and write its part atomically; return a small status record (with the
    part's row count, columns and SHA-256 when it succeeded).

    Never raises for a solver failure or a write failure (a full disk, say): the error is
    written to ``failed/`` when possible and returned.
    """
    import warnings

    from ..errors import StabilityWarning
    from ..analysis.forward import sweep
    t0 = time.process_time()
    part = os.path.join(outdir, "parts", f"task_{task_id}.csv")
    failed = os.path.join(outdir, "failed", f"task_{task_id}.json")
    try:
        d = Discretisation(**disc)
        opts = None if snap_time is None else Options(continuation=ContinuationOptions(snap_time=snap_time))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", StabilityWarning)     # the rows carry `stable`
            if "specimen" in fields:
                sp = specimen(fields["specimen"])
                df = sweep(sp, **{kind: list(points)}, psi0=fields["psi0"], disc=d, progress=False, options=opts)
            else:
                df = sweep(task_scene(fields), cauchy=list(points), disc=d, progress=False, options=opts)
        special = [_special_row(sp) for sp in df.attrs.get("special", ())]
        df.attrs = {}
        df.insert(0, "task", task_id)
        df.insert(1, "point", np.arange(len(df)))
        if columns:
            keep = ["task", "point", "cauchy"] + [c for c in ("specimen", "U", "lam", "eta", "weight",
                                                              "psi0", "root_stiffness") if c in df]
            df = df[keep + [c for c in columns if c in df and c not in keep]]
        df["task_cpu_s"] = time.process_time() - t0
        data = df.to_csv(index=False).encode()
        write_bytes(part, data)
        with contextlib.suppress(OSError):
            os.remove(failed)
        return {"task": task_id, "ok": True, "rows": len(df), "columns": list(df.columns),
                "sha256": _sha256(data), "cpu_s": time.process_time() - t0, "special": special}
    except (RodnlpError, OSError) as e:
        msg = str(e) if isinstance(e, RodnlpError) else f"cannot write the result: {e.strerror or e}"
        rec = {"task": task_id, "ok": False, "fields": fields, "error": type(e).__name__,
               "message": msg, "cpu_s": time.process_time() - t0}
        with contextlib.suppress(OSError):
            write_bytes(failed, json.dumps(rec, indent=1).encode())
        return rec


# ---------------------------------------------------------------------------
# The results folder
# ---------------------------------------------------------------------------
class _Folder:
    """A study's results folder: lock, manifest, the log of finished parts, their checks."""

    def __init__(self, outdir: str) -> None:
        self.dir = outdir
        self.parts = os.path.join(outdir, "parts")
        self.failed = os.path.join(outdir, "failed")
        self.manifest = os.path.join(outdir, "manifest.json")
        self.log = os.path.join(outdir, "done.jsonl")
        self._lock = None
        self.notes: list[str] = []

    # -- one run at a time -------------------------------------------------------
    def check_layout(self) -> None:
        """Refuse a folder whose study entries are of the wrong kind (``parts`` a file,
        ``done.jsonl`` a folder, ...) before anything is read or written."""
        for path, want_dir in ((self.parts, True), (self.failed, True), (self.manifest, False),
                               (self.log, False), (os.path.join(self.dir, ".lock"), False)):
            if os.path.lexists(path) and os.path.isdir(path) != want_dir:
                raise InputError(f"{path!r} should be a {'folder' if want_dir else 'file'} in a study folder; "
                                 "it was made by something else -- use another --out.", argument="out")

    def lock(self) -> None:
        import fcntl
        self.check_layout()
        path = os.path.join(self.dir, ".lock")
        try:
            fh = open(path, "a+")
        except OSError as e:
            raise InputError(f"cannot use {self.dir!r} as a study folder: {e.strerror or e}.",
                             argument="out") from None
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            fh.seek(0)
            who = fh.read().strip() or "another process"
            fh.close()
            raise RodnlpError(f"{self.dir} is in use by another `rodnlp study run` ({who}); wait for it "
                              "to finish, or use another --out.") from None
        fh.seek(0)
        fh.truncate()
        fh.write(f"pid {os.getpid()}")
        fh.flush()
        self._lock = fh

    def check_not_running(self) -> None:
        """Raise when a run holds the folder's lock (what it has not finished is not there yet)."""
        import fcntl
        path = os.path.join(self.dir, ".lock")
        if not os.path.isfile(path):
            return
        with open(path) as fh:
            try:
                fcntl.flock(fh, fcntl.LOCK_SH | fcntl.LOCK_NB)
            except OSError:
                who = fh.read().strip() or "another process"
                raise RodnlpError(f"{self.dir} is being written by a `rodnlp study run` ({who}); collect "
                                  "it when the run has finished.") from None

    def unlock(self) -> None:
        if self._lock is not None:
            self._lock.close()
            self._lock = None

    # -- layout ------------------------------------------------------------------
    def prepare(self, study: Study) -> None:
        """Check the manifest (:meth:`check_study`), then create the layout, remove stale temporary
        files and (re)write the manifest."""
        want = self.check_study(study)
        try:
            os.makedirs(self.parts, exist_ok=True)
            os.makedirs(self.failed, exist_ok=True)
        except OSError as e:
            raise InputError(f"cannot use {self.dir!r} as a study folder: {e.strerror or e}.",
                             argument="out") from None
        stale = [os.path.join(d, f) for d in (self.dir, self.parts, self.failed) for f in os.listdir(d)
                 if TEMP_MARK in f]                   # only rodnlp's own temporaries, never a user's file
        for f in stale:
            with contextlib.suppress(OSError):
                os.remove(f)
        if stale:
            self.notes.append(f"removed {len(stale)} stale temporary file(s) of an interrupted run")
        if want is not None:
            write_bytes(self.manifest, json.dumps(want).encode())

    def check_study(self, study: Study) -> dict | None:
        """Refuse a folder that holds another study (or a manifest.json that is not a study's);
        nothing is created.  Returns the manifest to write, None where it is already right."""
        self.specs = specs = {tid: task_spec(study, t) for tid, t in study.tasks}
        want = {"format": 3, "name": study.name, "tasks": dict(study.tasks), "specs": specs,
                "kind": study.kind, "points": list(study.points), "columns": study.columns,
                "source": study.source}
        old = self._read_manifest()
        from .. import version
        want["rodnlp_version"] = version.VERSION
        if old is not None:
            if old.get("format") in (2, 3) and old.get("rodnlp_version") != version.VERSION:
                made = old.get("rodnlp_version") or "an older version"
                raise InputError(f"{self.dir} holds results made by rodnlp {made}; this is rodnlp {version.VERSION}, "
                                 "and parts of two versions are never mixed: use another --out (or delete the "
                                 "folder to compute the study again).", argument="out")
            if old.get("format") == 3 and old.get("specs") != specs:
                raise InputError(f"{self.dir} holds results of a different study ({self._differs(old, specs)}); "
                                 "use another --out.", argument="out")
            if old.get("format") == 2 and old.get("source") != study.source:
                raise InputError(f"{self.dir} holds results of a different study file; use another "
                                 "--out.", argument="out")
            if old == want:
                return None
        else:                                            # no manifest: the records tell who made the parts
            foreign = [tid for tid, rec in self.records().items()
                       if "spec" in rec and rec["spec"] != specs.get(tid)]
            if foreign:
                raise InputError(f"{self.dir} holds parts of a different study (task {foreign[0]} and "
                                 f"{len(foreign) - 1} more were made by other scenes or sweeps) and its "
                                 "manifest is gone; use another --out.", argument="out")
        return want

    def _read_manifest(self) -> dict | None:
        """The folder's manifest, or None when there is none or it is damaged (noted).  A
        manifest.json that is not a study's, in a folder that holds no study, is the user's:
        refused, never replaced."""
        if not os.path.lexists(self.manifest):
            return None
        try:
            with open(self.manifest, "rb") as fh:
                old = json.loads(fh.read(1 << 26))
            if not isinstance(old, dict) or old.get("format") not in (2, 3):
                raise ValueError("not a rodnlp study manifest")
            return old
        except (OSError, ValueError, RecursionError) as e:
            if not os.path.isfile(self.log):
                raise InputError(f"{self.manifest!r} is not a rodnlp study manifest ({e}) and the folder "
                                 "holds no study; it is left alone -- use another --out.", argument="out") from None
            self.notes.append(f"the manifest was damaged ({e}); rewritten from the study file "
                              "(each part is checked against the task that made it)")
            return None

    @staticmethod
    def _differs(old: dict, specs: dict) -> str:
        olds = old.get("specs") or {}
        changed = [t for t in specs if olds.get(t) != specs[t]]
        if changed:
            return f"task {changed[0]} and {len(changed) - 1} more differ"
        return f"it had {len(olds)} tasks, this one {len(specs)}"

    # -- the log of finished parts ---------------------------------------------------
    def records(self) -> dict:
        """The last record of each task in the log (a torn last line, from a crash, is ignored)."""
        out = {}
        if not os.path.exists(self.log):
            return out
        with open(self.log, "rb") as fh:
            for line in fh:
                try:
                    rec = json.loads(line)
                except (ValueError, RecursionError):
                    continue
                if isinstance(rec, dict) and "task" in rec:
                    out[str(rec["task"])] = rec
        return out

    def record(self, rec: dict) -> None:
        line = json.dumps({k: rec[k] for k in ("task", "spec", "rows", "columns", "sha256", "cpu_s", "special")
                           if k in rec}) + "\n"
        try:
            if os.path.exists(self.log) and os.path.getsize(self.log):
                with open(self.log, "rb") as fh:            # a torn last line (a crash mid-write)
                    fh.seek(-1, os.SEEK_END)               # must not swallow this record
                    if fh.read(1) != b"\n":
                        line = "\n" + line
            with open(self.log, "a") as fh:
                fh.write(line)
                fh.flush()
                os.fsync(fh.fileno())
        except OSError as e:
            raise RodnlpError(f"cannot record the finished task {rec['task']} in {self.log}: "
                              f"{e.strerror or e}; the part is kept and will be re-checked on resume.") from None

    def check(self, tid: str, rec: dict | None, n_points: int, spec: str) -> str | None:
        """None if the part of task ``tid`` is whole, is what its record says, and was made by
        the task whose :func:`task_spec` is ``spec``; else why not."""
        path = os.path.join(self.parts, f"task_{tid}.csv")
        if rec is None:
            return "no record of it finishing" if os.path.exists(path) else "the part is missing"
        if rec.get("spec") != spec:
            return ("its record does not say what made it (an older rodnlp)" if "spec" not in rec
                    else "it was made by a different task (its record names another scene or sweep)")
        try:
            with open(path, "rb") as fh:
                data = fh.read()
        except OSError:
            return "the part is missing"
        if _sha256(data) != rec.get("sha256"):
            return "the part does not match its checksum (truncated or edited)"
        try:
            df = pd.read_csv(io.BytesIO(data), dtype={"task": str})
        except (ValueError, UnicodeDecodeError, pd.errors.ParserError) as e:
            return f"the part cannot be read ({e})"
        if len(df) != n_points or len(df) != rec.get("rows"):
            return f"{len(df)} rows instead of {n_points}"
        if list(df.columns) != rec.get("columns") or set(df["task"]) != {tid} or \
                not np.array_equal(df["point"].to_numpy(), np.arange(n_points)):
            return "its rows are not this task's"
        return None


def _check_scheduler(address: str) -> str:
    if not isinstance(address, str) or not re.fullmatch(SCHEDULER_PATTERN, address.strip()):
        raise InputError(f"`scheduler` must be an address like tcp://host:8786, got {address!r}.",
                         argument="scheduler")
    return address.strip()


@contextlib.contextmanager
def _no_sigint():
    """Start worker processes with SIGINT ignored (Ctrl-C is the driver's to handle, not a
    traceback in every worker); the driver's handler is restored after."""
    try:
        old = signal.signal(signal.SIGINT, signal.SIG_IGN)
    except ValueError:          # not the main thread: leave signals alone
        yield
        return
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)


WORKER_CONFIG = {
    "distributed.worker.profile.enabled": False,
    "distributed.nanny.pre-spawn-environ.MALLOC_TRIM_THRESHOLD_": 128 * 2 ** 20,
    "distributed.admin.tick.interval": "500ms",
    "distributed.admin.system-monitor.interval": "5s",
}
"""Dask settings of the local workers.  A task ran 17 % more CPU in a Dask worker than in a
plain process (studies/bench_study.py: 10.4 s against 8.9 s for the 16 benchmark sweeps):
Dask's statistical profiler samples the task thread every 10 ms, and the nanny sets
MALLOC_TRIM_THRESHOLD_ = 64 kB, so glibc hands the solver's short-lived arrays back to the
kernel and faults them in again; with these settings 9.2-9.5 s."""


def local_cluster(n_workers: int, **kwargs):
    """A Dask LocalCluster of ``n_workers`` one-thread processes with :data:`WORKER_CONFIG`."""
    import dask
    from dask.distributed import LocalCluster
    opts = dict(threads_per_worker=1, processes=True, dashboard_address=":0", silence_logs=50)
    with dask.config.set(WORKER_CONFIG):
        return LocalCluster(n_workers=n_workers, **{**opts, **kwargs})


def _run_tasks(client, folder: _Folder, study: Study, todo: list, outdir: str, summary: dict,
               show: bool, t0: float) -> None:
    """Submit ``todo`` to Dask and record each part as it finishes (into ``summary``)."""
    from dask.distributed import as_completed
    # Only the futures still running are held: a finished task's future is dropped at once,
    # so a worker lost later does not make Dask recompute it (and rewrite a recorded part).
    pending, task_of = {}, {}
    for tid, t in todo:
        f = client.submit(run_task, tid, t, study.kind, study.points, study.columns, study.disc,
                          outdir, study.snap_time, key=f"{study.name}-{tid}", pure=False)
        pending[f.key], task_of[f.key] = f, tid
    del f
    n_sub = len(pending)
    try:
        for k, fut in enumerate(as_completed(list(pending.values())), 1):
            pending.pop(fut.key, None)
            try:
                rec = fut.result()
            except (OSError, TimeoutError, KeyboardInterrupt):
                raise
            except Exception as e:            # e.g. KilledWorker: the task took workers down with it
                rec = {"task": task_of[fut.key], "ok": False, "message": f"{type(e).__name__}: {e}"}
            fut.release()
            del fut
            if rec["ok"]:
                rec["spec"] = folder.specs[rec["task"]]
                folder.record(rec)
                summary["done"] += 1
            else:
                summary["failed"] += 1
                summary["failures"].append((rec["task"], rec["message"][:200]))
            if show:
                el = time.perf_counter() - t0
                eta = el / k * (n_sub - k)
                print(f"\r  {k}/{n_sub} tasks ({summary['failed']} failed), "
                      f"{el:.0f} s, ETA {eta:.0f} s", end="", file=sys.stderr, flush=True)
        if show:
            print(file=sys.stderr)
    except KeyboardInterrupt:
        for f in pending.values():
            f.cancel()
        raise
    except (OSError, TimeoutError) as e:     # CommClosedError is an OSError: the scheduler went away
        raise RodnlpError(f"lost the Dask scheduler during the run ({type(e).__name__}: {e}); "
                          f"{summary['done']} task(s) of this run finished and are kept; run again "
                          "to resume.") from None


def run_study(study: Study, outdir: str, *, scheduler: str | None = None, workers: int | None = None,
              progress: bool | None = None, client=None, connect_timeout: float = 10.0) -> dict:
    """Run every unfinished (or damaged) task of ``study`` on Dask, writing under ``outdir``.

    ``scheduler``: address of an existing Dask scheduler (tcp://host:8786), checked and
    connected before anything is written; default a LocalCluster of ``workers`` processes
    (default: the number of CPUs, at most the number of tasks), one thread each.
    ``client``: an existing dask.distributed Client.  Returns a summary dict (counts, failures
    with reasons, what was repaired, wall time).  Ctrl-C, or losing the scheduler, stops
    the run with one clear error; what finished is kept and a new run resumes.
    """
    from dask.distributed import Client
    if scheduler is not None:
        scheduler = _check_scheduler(scheduler)
    if os.path.exists(outdir) and not os.path.isdir(outdir):
        raise InputError(f"`out` {outdir!r} is a file; give a folder.", argument="out")
    own, cluster = None, None
    if client is None and scheduler:
        try:
            client = own = Client(scheduler, timeout=connect_timeout)
        except (OSError, TimeoutError) as e:
            raise RodnlpError(f"cannot reach the Dask scheduler at {scheduler}: {e}. Nothing was "
                              "written; start the scheduler or drop --scheduler for a local cluster.") from None
    check_folder_target(outdir, "out")           # a path under a file is an InputError
    folder = _Folder(outdir)
    if os.path.isdir(outdir):
        folder.check_layout()
        folder.check_study(study)                # another study's folder: refused before anything is made
    try:
        os.makedirs(outdir, exist_ok=True)       # checked: the study's work starts here
    except OSError as e:
        raise InputError(f"cannot create the study folder {outdir!r}: {e.strerror or e}.", argument="out") from None
    folder.lock()
    try:
        folder.prepare(study)
        records = folder.records()
        n = len(study.points)
        todo, repaired = [], []
        for tid, t in study.tasks:
            why = folder.check(tid, records.get(tid), n, folder.specs[tid])
            if why is None:
                continue
            if tid in records:
                repaired.append((tid, why))
            todo.append((tid, t))
        folder.notes += [f"task {tid}: {why}; run again" for tid, why in repaired]
        t0 = time.perf_counter()
        summary = {"tasks": len(study.tasks), "skipped": len(study.tasks) - len(todo), "done": 0,
                   "failed": 0, "failures": [], "repaired": repaired, "notes": folder.notes}
        if not todo:
            summary["wall_s"] = 0.0
            return summary
        if client is None:
            nw = max(1, min(workers or os.cpu_count() or 1, len(todo)))
            with _no_sigint():
                cluster = local_cluster(nw)
            client = own = Client(cluster)
        show = sys.stderr.isatty() if progress is None else progress
        _run_tasks(client, folder, study, todo, os.path.abspath(outdir), summary, show, t0)
        summary["wall_s"] = time.perf_counter() - t0
        return summary
    finally:
        folder.unlock()
        if own is not None:
            with contextlib.suppress(Exception):
                own.close()
        if cluster is not None:
            with contextlib.suppress(Exception):
                cluster.close()


def collect(outdir: str) -> pd.DataFrame:
    """All verified parts of a study folder as one table, ordered by task and point.

    Every task of the folder's manifest is accounted for: its part is checked against its record
    (the task that made it, row count, columns, SHA-256); a task whose part is missing, damaged
    or made by something else is left out, as is any part that is no task of this study, and
    each is listed in ``attrs["left_out"]`` as (task, reason) pairs (re-running the study
    repairs them).  ``attrs["special"]``: the special points every joined task's sweep located
    (branch points, folds, changes of stability), a table with its task.  A folder that a run is using is refused (its parts are still coming).
    """
    if not os.path.isdir(os.path.join(outdir, "parts")):
        raise InputError(f"{outdir!r} is not a study result folder (no parts/ inside).", argument="folder")
    folder = _Folder(outdir)
    folder.check_layout()
    folder.check_not_running()
    try:
        with open(folder.manifest, "rb") as fh:
            man = json.loads(fh.read(1 << 26))
        n = len(man["points"])
        specs = man.get("specs") if man.get("format") == 3 else None
        tids = sorted(specs if specs is not None else man["tasks"])
    except (OSError, ValueError, KeyError, TypeError, AttributeError, RecursionError) as e:
        raise RodnlpError(f"the manifest of {outdir!r} is missing or damaged ({e}); run the study again "
                          "(`rodnlp study run FILE --out ...`) to rewrite it and check the parts.") from None
    if specs is None:
        raise RodnlpError(f"{outdir!r} was written by an older rodnlp whose records do not say which task "
                          "made each part; run the study again to check and repair it.")
    records = folder.records()
    frames, left_out = [], []
    for tid in tids:
        why = folder.check(tid, records.get(tid), n, specs[tid])
        if why is not None:
            left_out.append((tid, why))
            continue
        frames.append(pd.read_csv(os.path.join(folder.parts, f"task_{tid}.csv"), dtype={"task": str}))
    for f in sorted(os.listdir(folder.parts)):
        m = _PART.fullmatch(f)
        if m and m.group(1) not in specs:
            left_out.append((m.group(1), "the part is no task of this study"))
    df = (pd.concat(frames, ignore_index=True).sort_values(["task", "point"]).reset_index(drop=True)
          if frames else pd.DataFrame())
    joined = set(df["task"]) if len(df) else set()
    df.attrs["special"] = pd.DataFrame(
        [dict(task=tid, **sp) for tid in tids if tid in joined for sp in records[tid].get("special", [])],
        columns=["task", "kind", "param", "value", "lo", "hi", "branch", "status", "precision", "note"])
    df.attrs["left_out"] = left_out
    df.attrs["tasks"] = len(tids)
    return df
