"""What a command line reads and writes, checked before it runs: its outputs apart from its
inputs, locked against other runs, its inputs guarded; options given twice or unknown refused."""

from __future__ import annotations

import argparse
import contextlib
import os

from .errors import InputError

__all__ = ["OUT_FILES", "files_of", "run_command", "refuse_unknown", "refuse_repeated"]


OUT_FILES = {
    "sweep": ("sweep.csv", "sweep.png"),
    "sensitivity": ("sensitivity.csv", "ranked.csv", "tornado.png", "report.md", "sweep.csv", "sensitivity_sweep.csv",
                    "sensitivity.png"),
    "branch": ("branches.csv", "special_points.csv", "bifurcation.png"),
    "critical": ("critical.csv", "critical.png"),
    "modes": ("modes.csv", "shapes.csv", "modes.png", "modes.html"),
    "simulate": ("simulation.csv", "simulation.png"),
    "flutter": ("cycles.csv", "branch.csv", "bifurcation.png", "drag.png"),
    "design": ("equilibria.csv", "constraints.csv", "bounds.csv", "design.json"),
    "calibrate": ("estimates.csv", "residuals.csv", "curves.csv", "calibration.svg", "calibration.png",
                  "specimen.json", "report.md"),
    "study": ("manifest.json", "done.jsonl"),
}
"""The files each command writes in its ``--out`` folder (tables also get ``.meta.json``
beside them): checked against the command's inputs before any work."""
INPUT_ARGS = (("data", "--data"), ("specimen_file", "--specimen-file"), ("config", "--config"), ("file", "file"),
              ("vogel_table", "TABLE"))


def files_of(args) -> tuple[list, list, list]:
    """(outputs, inputs, locked) of a command line: the files it will write (argument, path),
    the files it reads, and the outputs locked for the time of the run."""
    inputs = [(name, getattr(args, key)) for key, name in INPUT_ARGS if isinstance(getattr(args, key, None), str)]
    outputs, locked = [], []
    out = getattr(args, "out", None) if args.command != "study" or args.study_command == "run" else None
    if isinstance(out, str):
        locked.append(("--out", out))
        names = OUT_FILES.get(args.command, ())
        for n in names:
            outputs += [("--out", os.path.join(out, n))] + ([("--out", os.path.join(out, n + ".meta.json"))]
                                                          if n.endswith(".csv") else [])
        if args.command == "sweep" or (args.command == "sensitivity" and "sweep.csv" in names):
            outputs.append(("--out", os.path.join(out, "sweep.diagnostics.csv")))
        if args.command == "reproduce":                  # many files: no input inside the folder at all
            real = os.path.realpath(out)
            for arg, path in inputs:
                if os.path.realpath(path).startswith(real + os.sep):
                    raise InputError(f"`--out` {out!r} holds the `{arg}` input {path!r}, and reproduce writes "
                                     "its many files there; choose another --out.", argument="--out")
    for key, name in (("table", "--table"), ("table_out", "--table"), ("plot", "--plot"), ("profile", "--profile")):
        v = getattr(args, key, None)
        if isinstance(v, str):
            outputs.append((name, v))
            locked.append((name, v))
    return outputs, inputs, locked


def run_command(cmd, args, ap) -> int:
    """Run one command with its outputs apart from its inputs and locked against other runs,
    and every input it reads protected from being written over."""
    from .output import INPUTS
    from .targets import check_apart
    from .output_lock import OutputLock
    outputs, inputs, locked = files_of(args)
    check_apart(outputs, inputs)
    token = INPUTS.set(set())
    try:
        with contextlib.ExitStack() as stack:
            for arg, path in locked:
                stack.enter_context(OutputLock([path], arg))
            return cmd(args, ap)
    finally:
        INPUTS.reset(token)


def refuse_unknown(extra: list[str], ap: argparse.ArgumentParser) -> None:
    """Refuse unknown arguments with the command's usage and the nearest option it has."""
    import difflib
    import re
    known = sorted(set(re.findall(r"--[a-z0-9][a-z0-9-]*", ap.format_help())))
    first = next((x for x in extra if x.startswith("-")), None)
    near = difflib.get_close_matches(first.split("=", 1)[0], known, n=1, cutoff=0.6) if first else []
    ap.error(f"unrecognized arguments: {' '.join(extra)}" + (f" (did you mean {near[0]}?)" if near else ""))


def refuse_repeated(argv: list[str], ap: argparse.ArgumentParser) -> None:
    """An option given twice is refused, not the last one silently kept (``--table a.csv --table
    b.csv``: which did the user want?); no option of rodnlp's may be repeated."""
    seen = set()
    for tok in argv:
        if tok == "--":
            break
        if tok.startswith("--"):
            name = tok.split("=", 1)[0]
            if name in seen:
                ap.error(f"{name} given twice; give it once")
            seen.add(name)
