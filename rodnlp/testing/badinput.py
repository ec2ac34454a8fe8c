"""A seeded campaign of bad (and hard but legal) inputs, as a careless or hurried user gives them.

Every case is one call of the API, one command line or one input file, with what must happen:
``refuse`` (a clear error: an :class:`~rodnlp.InputError` or exit status 2 with one line that
names the argument), ``accept`` (it runs), or ``either`` (it runs or is refused clearly, a
:class:`~rodnlp.SolveError` included).  A case runs in a sandbox folder that also holds the
user's own files (a notes file, a file whose name contains ``.tmp``, a link and a FIFO);
the outcome is classified:

* ``hang`` -- it did not finish within the time limit;
* ``security`` -- code planted by another user ran (:mod:`rodnlp.testing.hostile`);
* ``crash`` -- the process died of a signal (a bus error, a segmentation fault);
* ``damage`` -- a user's file changed, vanished or changed kind (a FIFO became a file);
* ``modes`` -- a user's file kept its content but lost its mode;
* ``litter`` -- a refused case left a file or folder behind;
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

OUTCOMES = ("clear error", "correct", "wrong refusal", "garbage", "traceback", "damage", "modes", "litter", "crash",
            "security", "hang")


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
        _setup_one(folder, name, text)


def _setup_one(folder: str, name: str, text: str) -> None:
    """One setup entry: a file with ``text``; ``text`` "<fifo>" or "<folder>" makes one, "->X" a
    symbolic link to X, "=>X" a hard link to X (beside it); a trailing "|600" sets the mode."""
    p = os.path.join(folder, name)
    if name.endswith("/") or text == "<folder>":
        os.makedirs(p, exist_ok=True)
        return
    os.makedirs(os.path.dirname(p) or ".", exist_ok=True)
    if text == "<fifo>":
        os.mkfifo(p)
    elif text.startswith("->"):
        os.symlink(text[2:], p)
    elif text.startswith("=>"):
        os.link(os.path.join(os.path.dirname(p), text[2:]), p)
    else:
        body, _, mode = text.rpartition("|") if text[-4:-3] == "|" and text[-3:].isdigit() else (text, "", "")
        with open(p, "w", encoding="utf-8") as fh:
            fh.write(body)
        if mode:
            os.chmod(p, int(mode, 8))


def tree(folder: str) -> set:
    """Every path in the sandbox outside the user's ``keep/`` (for litter)."""
    out = set()
    for root, dirs, files in os.walk(folder):
        rel = os.path.relpath(root, folder)
        if rel == "keep" or rel.startswith("keep" + os.sep):
            continue
        out |= {os.path.normpath(os.path.join(rel, n)) for n in dirs + files if not (rel == "." and n == "keep")}
    return out


def snapshot(folder: str, named: str = "", before: dict | None = None) -> dict:
    """What the user's files are: kind, link target, content hash (the FIFO is not read), mode.
    A file the case names as its output (``named``: the case's text) may change its content --
    writing to a link writes the file it points to -- never its kind or mode; its sidecars may
    appear beside it (``before``: the snapshot before the case; a sidecar that was there
    already is the user's and may not change); nothing else may change."""
    out = {}
    keep = os.path.join(folder, "keep")
    names = sorted(os.listdir(keep))
    free = {n for n in names if f"keep/{n}" in named}
    free |= {os.readlink(os.path.join(keep, n)) for n in free if os.path.islink(os.path.join(keep, n))}
    inodes = {os.stat(os.path.join(keep, n)).st_ino for n in free if os.path.exists(os.path.join(keep, n))}
    free |= {n for n in names if os.path.isfile(os.path.join(keep, n)) and os.stat(os.path.join(keep, n)).st_ino
             in inodes}                                   # a hard link of a named file sees its new content
    # a table's sidecars (X.meta.json, X.diagnostics.csv) appear beside the named output
    stems = {os.path.splitext(n)[0] + "." for n in names if f"keep/{n}" in named}
    sidecars = {n for n in names if any(n.startswith(st) for st in stems) and n.endswith((".meta.json", ".csv"))
                and (before is None or n not in before)}
    names = [n for n in names if n not in sidecars - free]
    for name in names:
        p = os.path.join(keep, name)
        st = os.lstat(p)
        mode = stat.S_IMODE(os.stat(p).st_mode) if os.path.exists(p) else None
        if name in free:
            out[name] = ("link", os.readlink(p)) if stat.S_ISLNK(st.st_mode) else (stat.S_IFMT(st.st_mode), mode)
            continue
        if stat.S_ISLNK(st.st_mode):
            out[name] = ("link", os.readlink(p), _hash(os.path.join(keep, os.readlink(p))), mode)
        elif stat.S_ISFIFO(st.st_mode):
            out[name] = ("fifo",)
        elif stat.S_ISDIR(st.st_mode):
            out[name] = ("folder", sorted(os.listdir(p)))
        else:
            out[name] = ("file", _hash(p), mode)
    return out


def _modes_only(before: dict, after: dict) -> bool:
    """Whether the snapshots differ only in the files' modes."""
    strip = {k: v[:-1] if v[0] in ("file", "link") or isinstance(v[0], int) else v for k, v in before.items()}
    return before != after and strip == {k: v[:-1] if v[0] in ("file", "link") or isinstance(v[0], int) else v
                                         for k, v in after.items()}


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


def run_api(body: str, env_out: dict | None = None) -> tuple[str, str]:
    """Run an API case here: ('ok' | 'input' | 'solve' | 'other', message); ``env_out`` gets
    the case's ``result``."""
    import warnings

    import numpy as np

    import rodnlp
    from rodnlp.errors import InputError, RodnlpError, SolveError
    env = {"rodnlp": rodnlp, "np": np, "os": os}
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
    if env_out is not None:
        env_out["result"] = env.get("result")
    return "ok", repr(env.get("result"))[:200]


def run_cli(argv: tuple, folder: str, timeout: float, extra_env: tuple = ()) -> tuple[str, str]:
    env = dict(os.environ, CI="true", **dict(extra_env))
    try:
        p = subprocess.run([sys.executable, "-m", "rodnlp.cli", *argv], cwd=folder, capture_output=True, text=True,
                           timeout=timeout, env=env, stdin=subprocess.DEVNULL)
    except subprocess.TimeoutExpired:
        return "hang", ""
    err = p.stderr.strip()
    if p.returncode < 0 or p.returncode in (134, 135, 136, 139):     # killed by a signal
        return "crash", f"exit {p.returncode}: {err[-300:]}"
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


def classify(expect: str, result: str, damaged: bool, modes: bool = False, litter: bool = False) -> str:
    if result in ("hang", "crash"):
        return result
    if modes:
        return "modes"
    if damaged:
        return "damage"
    if result == "other":
        return "traceback"
    if result == "ok":
        return "garbage" if expect == "refuse" else "correct"
    if expect == "accept":
        return "wrong refusal"
    if litter:
        return "litter"
    return "clear error"


def run_case(case: Case, folder: str, timeout: float = 120.0, here=None) -> dict:
    """Run one case in ``folder`` (a fresh sandbox is made there) and classify it; ``here``
    (``rodnlp.cli.main``) runs a command line in this process (no time limit)."""
    make_sandbox(folder, case.setup)
    named = case.body if case.kind == "api" else " ".join(case.body)
    before = snapshot(folder, named)
    files_before = tree(folder)
    reader = _drain_fifo(os.path.join(folder, "keep", "fifo"))
    cwd = os.getcwd()
    got: dict = {}
    try:
        if case.kind == "api":
            os.chdir(folder)
            try:
                result, message = run_api(case.body, got)
            finally:
                os.chdir(cwd)
        elif here is not None:
            with _environment(case.env):
                result, message = run_cli_here(case.body, folder, here)
        else:
            result, message = run_cli(case.body, folder, timeout, case.env)
    finally:
        if reader.is_alive():                  # release the reader if nothing opened the FIFO
            try:
                fd = os.open(os.path.join(folder, "keep", "fifo"), os.O_WRONLY | os.O_NONBLOCK)
                os.close(fd)
            except OSError:
                pass
    after = snapshot(folder, named, before)
    damaged = before != after
    litter = result in ("input", "solve") and bool(tree(folder) - files_before)
    outcome = classify(case.expect, result, damaged, _modes_only(before, after), litter)
    if case.must and outcome in ("correct", "clear error"):
        try:
            ok = eval(case.must, {"os": os}, {"result": got.get("result"), "folder": folder})   # noqa: S307
        except Exception:
            ok = False
        if not ok:
            outcome, message = case.fails_as, f"{case.must} is false (result {got.get('result')!r}); " + message
    body = case.body if case.kind == "api" else " ".join(case.body)
    if litter and outcome == "litter":
        message = f"left {sorted(tree(folder) - files_before)[:5]}; " + message
    return {"id": case.id, "group": case.group, "kind": case.kind, "expect": case.expect, "outcome": outcome,
            "result": result, "message": message.replace("\n", " | ")[:400], "case": body[:300],
            "damage": "" if not damaged else repr({k: (before.get(k), after.get(k)) for k in set(before) | set(after)
                                                   if before.get(k) != after.get(k)})[:300]}


class _environment:
    """Environment variables set for a command line run in this process, restored after."""

    def __init__(self, pairs: tuple) -> None:
        self.pairs, self.saved = dict(pairs), {}

    def __enter__(self):
        for k, v in self.pairs.items():
            self.saved[k] = os.environ.get(k)
            os.environ[k] = v
        return self

    def __exit__(self, *exc) -> None:
        for k, v in self.saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
