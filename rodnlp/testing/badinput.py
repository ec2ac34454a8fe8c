"""A seeded campaign of bad (and hard but legal) inputs, as a careless or hurried user gives them.

Every case is one call of the API, one command line or one input file, with what must happen:
``refuse`` (a clear error: an :class:`~rodnlp.InputError` or exit status 2 with one line that
names the argument), ``accept`` (it runs), or ``either`` (it runs or is refused clearly, a
:class:`~rodnlp.SolveError` included).  A case runs in a sandbox folder that also holds the
user's own files (a notes file, a file whose name contains ``.tmp``, a link and a FIFO);
the outcome is classified:

* ``hang`` -- it did not finish within the time limit;
* ``damage`` -- a user's file changed, vanished or changed kind (a FIFO became a file);
* ``traceback`` -- an exception that is not rodnlp's own, or a traceback on stderr;
* ``garbage`` -- a ``refuse`` case that ran and returned (a wrong input accepted silently);
* ``wrong refusal`` -- an ``accept`` case that was refused;
* ``clear error`` / ``correct`` -- what should happen.

:func:`cases` builds the list (deterministic for a seed); :func:`run_case` runs one in this
process (API cases) or a child process (command lines); ``studies/badinput_campaign.py`` runs
them all, each in its own process with a timeout, and writes the summary.
"""

from __future__ import annotations

import hashlib
import os
import stat
import subprocess
import sys
import traceback

from .badinput_cases import Case, cases

__all__ = ["Case", "cases", "run_case", "classify", "make_sandbox", "OUTCOMES"]

OUTCOMES = ("clear error", "correct", "wrong refusal", "garbage", "traceback", "damage", "hang")


# ---------------------------------------------------------------------------
# Running and classifying one case
# ---------------------------------------------------------------------------
def make_sandbox(folder: str, setup: tuple = ()) -> None:
    """The user's own files (in ``keep/``) and the case's files."""
    keep = os.path.join(folder, "keep")
    os.makedirs(keep, exist_ok=True)
    for name, text in (("notes.txt", "my notes\n"), ("notes.tmp.txt", "mine\n"), ("draft.tmpl", "mine\n"),
                       ("data.csv", "psi0,U,quantity,value,std\n45,10,drag_N,0.05,0.01\n45,20,drag_N,0.15,0.01\n")):
        with open(os.path.join(keep, name), "w") as fh:
            fh.write(text)
    if not os.path.lexists(os.path.join(keep, "link.csv")):
        os.symlink("data.csv", os.path.join(keep, "link.csv"))
    if not os.path.exists(os.path.join(keep, "fifo")):
        os.mkfifo(os.path.join(keep, "fifo"))
    for name, text in setup:
        p = os.path.join(folder, name)
        if name.endswith("/"):
            os.makedirs(p, exist_ok=True)
            continue
        os.makedirs(os.path.dirname(p) or ".", exist_ok=True)
        with open(p, "w", encoding="utf-8") as fh:
            fh.write(text)


def snapshot(folder: str, named: str = "") -> dict:
    """What the user's files are: kind, link target, content hash (the FIFO is not read).  A file
    the case names as its output (``named``: the case's text) may change its content -- writing
    to a link writes the file it points to -- never its kind, its sidecars may appear beside it,
    and nothing else may change."""
    out = {}
    keep = os.path.join(folder, "keep")
    names = sorted(os.listdir(keep))
    free = {n for n in names if f"keep/{n}" in named}
    free |= {os.readlink(os.path.join(keep, n)) for n in free if os.path.islink(os.path.join(keep, n))}
    # a table's sidecars (X.meta.json, X.diagnostics.csv) appear beside the named output
    stems = {os.path.splitext(n)[0] + "." for n in names if f"keep/{n}" in named}
    sidecars = {n for n in names if any(n.startswith(st) for st in stems) and n.endswith((".meta.json", ".csv"))}
    names = [n for n in names if n not in sidecars - free]
    for name in names:
        p = os.path.join(keep, name)
        st = os.lstat(p)
        if name in free:
            out[name] = ("link", os.readlink(p)) if stat.S_ISLNK(st.st_mode) else (stat.S_IFMT(st.st_mode),)
            continue
        if stat.S_ISLNK(st.st_mode):
            out[name] = ("link", os.readlink(p), _hash(os.path.join(keep, os.readlink(p))))
        elif stat.S_ISFIFO(st.st_mode):
            out[name] = ("fifo",)
        else:
            out[name] = ("file", _hash(p))
    return out


def _hash(p: str) -> str:
    try:
        with open(p, "rb") as fh:
            return hashlib.sha256(fh.read()).hexdigest()[:16]
    except OSError:
        return "missing"


def _drain_fifo(path: str):
    """A reader for the sandbox FIFO (a case writing to it must not block forever)."""
    import threading

    def read():
        try:
            fd = os.open(path, os.O_RDONLY)
            while os.read(fd, 65536):
                pass
            os.close(fd)
        except OSError:
            pass
    t = threading.Thread(target=read, daemon=True)
    t.start()
    return t


def run_api(body: str) -> tuple[str, str]:
    """Run an API case here: ('ok' | 'input' | 'solve' | 'other', message)."""
    import warnings

    import numpy as np

    import rodnlp
    from rodnlp.errors import InputError, RodnlpError, SolveError
    env = {"rodnlp": rodnlp, "np": np}
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            exec(compile(body, "<case>", "exec"), env)
    except InputError as e:
        return "input", f"[{e.argument}] {e}"
    except SolveError as e:
        return "solve", str(e)
    except RodnlpError as e:
        return "solve", str(e)
    except Exception:
        return "other", traceback.format_exc(limit=4)
    return "ok", repr(env.get("result"))[:200]


def run_cli(argv: tuple, folder: str, timeout: float) -> tuple[str, str]:
    env = dict(os.environ, CI="true")
    try:
        p = subprocess.run([sys.executable, "-m", "rodnlp.cli", *argv], cwd=folder, capture_output=True, text=True,
                           timeout=timeout, env=env, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return "hang", ""
    err = p.stderr.strip()
    if "Traceback" in err:
        return "other", err[-600:]
    if p.returncode == 0:
        return "ok", p.stdout[-200:]
    if p.returncode == 2:
        return "input", err.splitlines()[-1][:300] if err else ""
    return "solve", err[-300:]


def run_cli_here(argv: tuple, folder: str, main) -> tuple[str, str]:
    """A command line run in this process by ``main`` (``rodnlp.cli.main``, passed in: the
    testing layer sits below the command line; argparse's exit is caught): for the tests' fast
    subset, where a refusal needs no process of its own."""
    import contextlib
    import io

    err, cwd = io.StringIO(), os.getcwd()
    os.chdir(folder)
    try:
        with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
            try:
                code = main(list(argv))
            except SystemExit as e:
                code = e.code if isinstance(e.code, int) else 2
    except Exception:
        return "other", traceback.format_exc(limit=4)
    finally:
        os.chdir(cwd)
    text = err.getvalue().strip()
    if code == 0:
        return "ok", ""
    return ("input" if code == 2 else "solve"), (text.splitlines()[-1] if text else "")[:300]


def classify(expect: str, result: str, damaged: bool) -> str:
    if result == "hang":
        return "hang"
    if damaged:
        return "damage"
    if result == "other":
        return "traceback"
    if result == "ok":
        return "garbage" if expect == "refuse" else "correct"
    if expect == "accept":
        return "wrong refusal"
    return "clear error"


def run_case(case: Case, folder: str, timeout: float = 120.0, here=None) -> dict:
    """Run one case in ``folder`` (a fresh sandbox is made there) and classify it; ``here``
    (``rodnlp.cli.main``) runs a command line in this process (no time limit)."""
    make_sandbox(folder, case.setup)
    named = case.body if case.kind == "api" else " ".join(case.body)
    before = snapshot(folder, named)
    reader = _drain_fifo(os.path.join(folder, "keep", "fifo"))
    cwd = os.getcwd()
    try:
        if case.kind == "api":
            os.chdir(folder)
            try:
                result, message = run_api(case.body)
            finally:
                os.chdir(cwd)
        elif here is not None:
            result, message = run_cli_here(case.body, folder, here)
        else:
            result, message = run_cli(case.body, folder, timeout)
    finally:
        if reader.is_alive():                  # release the reader if nothing opened the FIFO
            try:
                fd = os.open(os.path.join(folder, "keep", "fifo"), os.O_WRONLY | os.O_NONBLOCK)
                os.close(fd)
            except OSError:
                pass
    after = snapshot(folder, named)
    damaged = before != after
    outcome = classify(case.expect, result, damaged)
    body = case.body if case.kind == "api" else " ".join(case.body)
    return {"id": case.id, "group": case.group, "kind": case.kind, "expect": case.expect, "outcome": outcome,
            "result": result, "message": message.replace("\n", " | ")[:400], "case": body[:300],
            "damage": "" if not damaged else repr({k: (before.get(k), after.get(k)) for k in set(before) | set(after)
                                                   if before.get(k) != after.get(k)})[:300]}

