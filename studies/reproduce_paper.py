"""Regenerate the paper's model figures and Table 3 (same as `rodnlp reproduce`).

    python studies/reproduce_paper.py [--out studies/results/report]
"""

from __future__ import annotations

import argparse

from rodnlp.paper.reproduce import reproduce

if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default="studies/results/report")
    reproduce(ap.parse_args().out)
