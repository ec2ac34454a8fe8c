"""Study: a campaign of seeded bad inputs (rodnlp/testing/badinput.py) -- the API, the command
line, input files and study folders, as a careless or hurried user gives them.

Each case runs in its own process with a time limit, in a sandbox folder holding the user's own
files (a notes file, a file with .tmp in its name, a link, a FIFO), and is classified as clear
error / correct / wrong refusal / garbage (a wrong input accepted) / traceback / damage (a user's
file changed) / hang.  Target: 0 damage, 0 garbage, 0 tracebacks, 0 hangs.

    python studies/badinput_campaign.py [--workers 2] [--timeout 120] [--only GROUP] [--out DIR]

Writes DIR/results.jsonl as each case finishes (a rerun skips the cases already there),
DIR/summary.md (counts per group and outcome) and DIR/problems.csv (every case that did not
end as it should).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse
import collections
import json
import shutil
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor, as_completed

import pandas as pd

from rodnlp.testing.badinput import OUTCOMES, cases, run_case

CHILD = ("import json, sys; from rodnlp.testing.badinput import cases, run_case; "
         "c = {x.id: x for x in cases()}[sys.argv[1]]; print(json.dumps(run_case(c, sys.argv[2])))")
GOOD = {"clear error", "correct"}


def one(case, timeout: float) -> dict:
    folder = tempfile.mkdtemp(prefix=f"badinput-{case.id}-")
    t0 = time.perf_counter()
    try:
        if case.kind == "cli":
            rec = run_case(case, folder, timeout)
        else:
            try:
                p = subprocess.run([sys.executable, "-c", CHILD, case.id, folder], capture_output=True, text=True,
                                   timeout=timeout, stdin=subprocess.DEVNULL)
                lines = [ln for ln in p.stdout.splitlines() if ln.startswith("{")]
                rec = json.loads(lines[-1]) if lines else dict(
                    id=case.id, group=case.group, kind=case.kind, expect=case.expect, outcome="traceback",
                    result="crash", message=p.stderr[-400:].replace("\n", " | "), case=case.body[:300], damage="")
            except subprocess.TimeoutExpired:
                rec = dict(id=case.id, group=case.group, kind=case.kind, expect=case.expect, outcome="hang",
                           result="hang", message=f"no end after {timeout:g} s", case=case.body[:300], damage="")
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    rec["wall_s"] = round(time.perf_counter() - t0, 2)
    return rec


def summarise(df: pd.DataFrame, out: str) -> str:
    counts = df.groupby(["group", "outcome"]).size().unstack(fill_value=0)
    counts = counts.reindex(columns=[o for o in OUTCOMES if o in counts.columns])
    total = df.outcome.value_counts().reindex(OUTCOMES, fill_value=0)
    lines = ["# Bad-input campaign\n",
             f"{len(df)} cases (`python studies/badinput_campaign.py`; rodnlp/testing/badinput.py), each in its "
             "own process with a time limit, in a sandbox holding the user's own files.\n",
             "| outcome | cases |", "|---|---|"] + [f"| {k} | {v} |" for k, v in total.items()]
    lines += ["", "Per group:", "", "| group | " + " | ".join(counts.columns) + " |",
              "|---|" + "---|" * len(counts.columns)]
    lines += [f"| {g} | " + " | ".join(str(v) for v in row) + " |" for g, row in counts.iterrows()]
    bad = df[~df.outcome.isin(GOOD)]
    bad.to_csv(os.path.join(out, "problems.csv"), index=False)
    lines += ["", f"{len(bad)} case(s) did not end as they should: problems.csv."]
    text = "\n".join(lines) + "\n"
    with open(os.path.join(out, "summary.md"), "w") as fh:
        fh.write(text)
    return text


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--timeout", type=float, default=120.0)
    ap.add_argument("--only", help="run only this group (e.g. 'sweep')")
    ap.add_argument("--out", default="studies/results/badinput")
    ap.add_argument("--fresh", action="store_true", help="forget earlier results")
    ap.add_argument("--rerun-problems", action="store_true",
                    help="run again the cases that did not end as they should (after a fix)")
    a = ap.parse_args()
    os.makedirs(a.out, exist_ok=True)
    log = os.path.join(a.out, "results.jsonl")
    if a.fresh and os.path.exists(log):
        os.remove(log)
    done = set()
    if os.path.exists(log):
        with open(log) as fh:
            recs = [json.loads(ln) for ln in fh if ln.strip()]
        last = {r["id"]: r for r in recs}
        done = {i for i, r in last.items() if not (a.rerun_problems and r["outcome"] not in GOOD)}
    todo = [c for c in cases() if c.id not in done and (a.only is None or c.group == a.only)]
    print(f"{len(todo)} case(s) to run ({len(done)} already done)", file=sys.stderr)
    seen = collections.Counter()
    with ThreadPoolExecutor(a.workers) as pool, open(log, "a") as fh:
        futs = [pool.submit(one, c, a.timeout) for c in todo]
        for k, f in enumerate(as_completed(futs), 1):
            rec = f.result()
            fh.write(json.dumps(rec) + "\n")
            fh.flush()
            seen[rec["outcome"]] += 1
            if k % 20 == 0 or k == len(futs):
                print(f"  {k}/{len(futs)}: " + ", ".join(f"{o} {n}" for o, n in seen.items()), file=sys.stderr)
    with open(log) as fh:
        df = pd.DataFrame([json.loads(ln) for ln in fh if ln.strip()])
    df = df.drop_duplicates("id", keep="last").sort_values("id")
    print(summarise(df, a.out))


if __name__ == "__main__":
    main()
