"""Specimens as JSON files: a calibrated specimen is written by ``rodnlp calibrate`` and read by
every command through ``--specimen-file``."""

from __future__ import annotations

import json
import os

from ..checks import input_text
from ..errors import InputError
from ..model.scene import Specimen
from ..output import write_json

__all__ = ["write_specimen", "read_specimen"]


def write_specimen(sp: Specimen, path: str) -> None:
    """Write a specimen's fields (:meth:`rodnlp.Specimen.to_dict`) as JSON."""
    write_json(path, {"specimen": sp.to_dict()})


def read_specimen(path: str) -> Specimen:
    """The specimen of a file written by :func:`write_specimen`; InputError naming the file and
    what is wrong."""
    p = os.fspath(path)
    text = input_text(p, "specimen", argument="specimen-file")
    try:
        data = json.loads(text)
    except (ValueError, RecursionError) as e:
        raise InputError(f"{p}: not a JSON specimen file ({e}).", argument="specimen-file") from None
    if not isinstance(data, dict) or "specimen" not in data:
        raise InputError(f"{p}: expected an object with a \"specimen\" table (as rodnlp calibrate writes).",
                         argument="specimen-file")
    try:
        return Specimen.from_dict(data["specimen"])
    except (InputError, TypeError) as e:
        raise InputError(f"{p}: {e}", argument="specimen-file") from None
