"""The design's expression language, on its own: what it accepts, what it computes, what it refuses."""


import pytest

import rodnlp
from rodnlp.analysis.design.expressions import compile_expression, names_used, parse_constraint

VALUES = {"z_tip": [0.5, 0.7], "root_twist": [-1.5, 2.0], "lam": [0.25, 0.25]}


def env(name, i):
    return VALUES[name][0 if i is None else i]


@pytest.mark.parametrize("text, point, expect", [
    ("z_tip", 0, 0.5),
    ("z_tip[1]", 0, 0.7),                      # an index picks the operating point
    ("abs(root_twist)", 0, 1.5),
    ("1/lam - 1", None, 3.0),                   # the fibre budget of Eq. 33
    ("-z_tip + 2 * lam ** 2", 1, -0.7 + 0.125),
    ("sqrt(lam) + exp(0) + log(1)", 0, 1.5),
])
def test_values(text, point, expect):
    f = compile_expression(text, set(VALUES))
    assert float(f(env, point)) == pytest.approx(expect, rel=1e-15)


def test_names_and_indices():
    assert names_used("z_tip[1] + abs(root_twist) - lam") == ({"z_tip", "root_twist", "lam", "abs"}, {1})


@pytest.mark.parametrize("text, sense, bound", [("z_tip >= 0.5", ">=", 0.5), (" 1/lam - 1 <= 3 ", "<=", 3.0),
                                                ("abs(root_twist)<=2e-1", "<=", 0.2)])
def test_parse_constraint(text, sense, bound):
    c = parse_constraint(text)
    assert (c.sense, c.bound, c.text) == (sense, bound, text.strip())


@pytest.mark.parametrize("text, msg", [
    ("__import__('os')", "only numbers, names"),
    ("z_tip.real", "only numbers, names"),
    ("height", "unknown name 'height'"),
    ("z_tip[lam]", "index must be a whole number"),
    ("z_tip +", "not a valid expression"),
    ("max(z_tip, 1)", "only numbers, names"),
    ("True", "only numbers, names"),
])
def test_refused(text, msg):
    with pytest.raises(rodnlp.InputError, match=msg) as e:
        compile_expression(text, set(VALUES))
    assert e.value.argument == "constraints"


@pytest.mark.parametrize("text, msg", [("z_tip > 0.5", "must contain '<=' or '>='"),
                                       ("z_tip >= big", "must be a number"),
                                       ("z_tip >= inf", "must be finite"),
                                       (0.5, "must be a string")])
def test_bad_constraints(text, msg):
    with pytest.raises(rodnlp.InputError, match=msg):
        parse_constraint(text)
