"""A small, safe expression language for design objectives and constraints.

Constraints read like ``"z_tip >= 0.5"``, ``"abs(root_twist) <= 2"``, ``"z_tip[1] >= 0.6"``
(only at operating point 1) or ``"1/lam - 1 <= 3"`` (on design variables).  The left side
may use numbers, the allowed names, ``+ - * / **``, ``abs sqrt log exp`` and ``name[i]``;
nothing else is evaluated (the text is parsed with :mod:`ast`, never ``eval``'d).  A
compiled expression is a function ``f(env, i)`` where ``env(name, i)`` returns the value of
a name at operating point ``i`` (CasADi symbols in the design NLP, numbers in tests).
"""

from __future__ import annotations

import ast
import math
from collections.abc import Callable
from dataclasses import dataclass

import casadi as ca

from ...errors import InputError
from ...limits import MAX_EXPONENT, MAX_EXPRESSION_DEPTH, MAX_EXPRESSION_LENGTH, MAX_LITERAL

__all__ = ["Constraint", "parse_constraint", "compile_expression", "names_used"]

_BINOPS = {ast.Add: lambda a, b: a + b, ast.Sub: lambda a, b: a - b,
           ast.Mult: lambda a, b: a * b, ast.Div: lambda a, b: a / b,
           ast.Pow: lambda a, b: a ** b}
_FUNCS = {"abs": ca.fabs, "sqrt": ca.sqrt, "log": ca.log, "exp": ca.exp}


def _excerpt(text: str, n: int = 60) -> str:
    """The text, cut to n characters for messages."""
    t = " ".join(str(text).split())
    return repr(t if len(t) <= n else t[: n - 3] + "...")


def _constant(node: ast.AST) -> float | None:
    """The value of a tree of numbers joined by + - * / and signs (no powers, so its size is
    bounded by the literals'), or None if it is not one."""
    if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and not isinstance(node.value, bool):
        return float(node.value)
    if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
        v = _constant(node.operand)
        return None if v is None else (-v if isinstance(node.op, ast.USub) else v)
    if isinstance(node, ast.BinOp) and isinstance(node.op, (ast.Add, ast.Sub, ast.Mult, ast.Div)):
        a, b = _constant(node.left), _constant(node.right)
        if a is None or b is None or (isinstance(node.op, ast.Div) and b == 0.0):
            return None
        return _BINOPS[type(node.op)](a, b)
    return None


def _is_zero(node: ast.AST) -> bool:
    """A constant denominator that is zero (``0``, ``1 - 1``, ``0/1``)."""
    if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div) and _is_zero(node.left) \
            and _constant(node.right) not in (None, 0.0):
        return True
    return _constant(node) == 0.0


def _parse(text: str, what: str) -> ast.AST:
    """ast.parse within the limits of :mod:`rodnlp.limits` (length, depth, literal sizes)."""
    if not isinstance(text, str):
        raise InputError(f"{what} must be a string, got {type(text).__name__}.", argument="constraints")
    if len(text) > MAX_EXPRESSION_LENGTH:
        raise InputError(f"{what} {_excerpt(text)} is {len(text)} characters long; at most "
                         f"{MAX_EXPRESSION_LENGTH} are allowed.", argument="constraints")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        raise InputError(f"{what} {_excerpt(text)} is not a valid expression.", argument="constraints") from None
    stack = [(tree.body, 1)]
    while stack:
        node, depth = stack.pop()
        if depth > MAX_EXPRESSION_DEPTH:
            raise InputError(f"{what} {_excerpt(text)} is nested more than {MAX_EXPRESSION_DEPTH} deep.",
                             argument="constraints")
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and \
                not isinstance(node.value, bool) and not abs(node.value) <= MAX_LITERAL:
            raise InputError(f"{what} {_excerpt(text)}: the number {_excerpt(node.value, 20)} is larger "
                             f"than {MAX_LITERAL:g}.", argument="constraints")
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Div) and _is_zero(node.right):
            raise InputError(f"{what} {_excerpt(text)} divides by zero.", argument="constraints")
        if isinstance(node, ast.BinOp) and isinstance(node.op, ast.Pow):
            e = node.right
            value = _constant(e)
            if value is None and not isinstance(e, (ast.Name, ast.Subscript)):
                raise InputError(f"{what} {_excerpt(text)}: an exponent must be a number, a name, or "
                                 "numbers combined with + - * /.", argument="constraints")
            if value is not None and not abs(value) <= MAX_EXPONENT:
                raise InputError(f"{what} {_excerpt(text)}: exponents are at most {MAX_EXPONENT:g} in size.",
                                 argument="constraints")
        stack += [(c, depth + 1) for c in ast.iter_child_nodes(node)]
    return tree


def compile_expression(text: str, names: set[str], what: str = "constraint") -> Callable:
    """Parse ``text`` into a function ``f(env, i)``, allowing the given names, numbers,
    + - * / **, abs/sqrt/log/exp and name[k] (the value at operating point k).

    Raises InputError (argument ``constraints``) naming the text (an excerpt) and what is
    wrong; expressions longer, deeper or with larger literals than :mod:`rodnlp.limits`
    allows are refused before anything is built.
    """
    tree = _parse(text, what)
    text = _excerpt(text)[1:-1]

    def build(node):
        if isinstance(node, ast.Constant) and isinstance(node.value, (int, float)) and \
                not isinstance(node.value, bool):
            v = float(node.value)
            return lambda env, i: v
        if isinstance(node, ast.Name):
            if node.id not in names:
                raise InputError(f"{what} {text!r}: unknown name {node.id!r}; known: "
                                 f"{', '.join(sorted(names))}.", argument="constraints")
            return lambda env, i, n=node.id: env(n, i)
        if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name):
            idx = node.slice
            if not (isinstance(idx, ast.Constant) and isinstance(idx.value, int)
                    and not isinstance(idx.value, bool)):
                raise InputError(f"{what} {text!r}: an index must be a whole number.",
                                 argument="constraints")
            inner = build(node.value)
            return lambda env, i, k=idx.value, f=inner: f(env, k)
        if isinstance(node, ast.BinOp) and type(node.op) in _BINOPS:
            a, b, op = build(node.left), build(node.right), _BINOPS[type(node.op)]
            return lambda env, i: op(a(env, i), b(env, i))
        if isinstance(node, ast.UnaryOp) and isinstance(node.op, (ast.USub, ast.UAdd)):
            a = build(node.operand)
            s = -1.0 if isinstance(node.op, ast.USub) else 1.0
            return lambda env, i: s * a(env, i)
        if isinstance(node, ast.Call) and isinstance(node.func, ast.Name) and \
                node.func.id in _FUNCS and len(node.args) == 1 and not node.keywords:
            a, fn = build(node.args[0]), _FUNCS[node.func.id]
            return lambda env, i: fn(a(env, i))
        raise InputError(f"{what} {text!r}: only numbers, names, + - * / **, and "
                         "abs/sqrt/log/exp are allowed.", argument="constraints")

    f = build(tree.body)
    if not any(isinstance(n, ast.Name) for n in ast.walk(tree)):
        raise InputError(f"{what} {text!r} is a constant: it names no output or design variable, so it "
                         "constrains nothing (or nothing can satisfy it).", argument="constraints")
    return f


def names_used(text: str) -> tuple[set[str], set[int]]:
    """The names an expression uses, and the operating-point indices it names."""
    tree = _parse(text, "constraint")
    used = {n.id for n in ast.walk(tree) if isinstance(n, ast.Name)}
    idx = {n.slice.value for n in ast.walk(tree)
           if isinstance(n, ast.Subscript) and isinstance(n.slice, ast.Constant)}
    return used, idx


@dataclass(frozen=True)
class Constraint:
    """A parsed constraint ``lhs <= bound`` or ``lhs >= bound``."""

    text: str
    lhs: str
    sense: str
    """``"<="`` or ``">="``."""
    bound: float


def parse_constraint(text: str) -> Constraint:
    """Split ``"expr <= number"`` / ``"expr >= number"`` (the expression is compiled later,
    against the names the problem knows)."""
    if not isinstance(text, str):
        raise InputError(f"each constraint must be a string like 'z_tip >= 0.5', got {_excerpt(text)}.",
                         argument="constraints")
    if len(text) > MAX_EXPRESSION_LENGTH:
        raise InputError(f"constraint {_excerpt(text)} is {len(text)} characters long; at most "
                         f"{MAX_EXPRESSION_LENGTH} are allowed.", argument="constraints")
    for sense in ("<=", ">="):
        if sense in text:
            lhs, rhs = text.split(sense, 1)
            try:
                bound = float(rhs)
            except ValueError:
                raise InputError(f"constraint {_excerpt(text)}: the right-hand side must be a number.",
                                 argument="constraints") from None
            if not math.isfinite(bound):
                raise InputError(f"constraint {_excerpt(text)}: the bound must be finite.", argument="constraints")
            return Constraint(text.strip(), lhs.strip(), sense, bound)
    raise InputError(f"constraint {_excerpt(text)} must contain '<=' or '>=' (e.g. 'z_tip >= 0.5').",
                     argument="constraints")
