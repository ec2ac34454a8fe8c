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


UNITS = {"L": "m", "d": "m", "EI_y": "N m^2", "EI_x": "N m^2", "GJ": "N m^2", "mass": "kg", "rho": "kg/m^3",
         "g": "m/s^2", "C_D": "1", "root_stiffness": "N m/rad", "lam": "1", "eta": "1"}
"""The units of a specimen file's quantities (written into the file)."""


def write_specimen(sp: Specimen, path: str, provenance: dict | None = None) -> None:
    """Write a specimen's fields (:meth:`rodnlp.Specimen.to_dict`, read back by
    :func:`read_specimen`) as JSON, with its physical rigidities (EI_x, GJ beside the ratios
    lam, eta), the units of every quantity and, for a calibrated one, its ``provenance`` (the
    data file's SHA-256, the fitted names, the date, rodnlp's version)."""
    doc = {"specimen": sp.to_dict(),
           "rigidities": {k: v for k, v in sp.rigidities().items()},
           "units": {k: u for k, u in UNITS.items()}}
    if provenance:
        doc["provenance"] = provenance
    write_json(path, doc)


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
