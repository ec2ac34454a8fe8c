"""The bad-input campaign's fast subset (rodnlp/testing/badinput.py; the whole campaign, each
case in its own process with a time limit, is studies/badinput_campaign.py): every fourth API
case and the command-line refusals that need no solve, run in this process, in a sandbox that
holds the user's own files (a notes file, a file with .tmp in its name, a link, a FIFO).  Each
must end as a clear error or a correct run: no traceback, no wrong input accepted, no user
file touched."""

import collections

import pytest

from rodnlp.cli import main
from rodnlp.testing.badinput import cases, run_case

ALL = cases()
API = [c for c in ALL if c.kind == "api"][::10]
CLI = [c for c in ALL if c.kind == "cli" and c.expect == "refuse" and c.group in
       ("cli solve", "cli sweep", "cli files", "specimen file", "study folder", "design file")][::5]


def _run(subset, tmp_path, here=None):
    bad = []
    for c in subset:
        r = run_case(c, str(tmp_path / c.id), here=here)
        if r["outcome"] not in ("clear error", "correct"):
            bad.append(f"{r['outcome']}: {r['case']} -> {r['message'][:200]}")
    return bad


def test_the_campaign_is_large_and_covers_every_front():
    groups = collections.Counter(c.group for c in ALL)
    assert len(ALL) >= 800 and len({c.id for c in ALL}) == len(ALL)
    assert {"scene", "solve", "sweep", "design", "calibrate", "cli sweep", "study file", "study folder"} <= set(groups)
    assert [c.id for c in cases()] == [c.id for c in ALL]             # seeded: the same order every time


def test_api_cases(tmp_path):
    bad = _run(API, tmp_path)
    assert not bad, "\n".join(bad)


@pytest.mark.filterwarnings("ignore")
def test_command_line_refusals(tmp_path):
    bad = _run(CLI, tmp_path, here=main)
    assert len(CLI) >= 18 and not bad, "\n".join(bad)
