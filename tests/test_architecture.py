"""The package's shape: layers without import cycles, no private names across modules, and a
public face that exports what its docstring lists."""

import ast
import pathlib

import pytest

import rodnlp

PKG = pathlib.Path(rodnlp.__file__).parent

LAYERS = [
    {"errors", "numerics", "limits", "lazy"},
    {"scene"},
    {"model"},
    {"collocation"},
    {"newton"},
    {"equilibrium"},
    {"core"},
    {"stability"},
    {"continuation"},
    {"follow"},
    {"solvers"},
    {"sensitivity", "bifurcation", "expressions", "design", "reference", "campaign"},
    {"config", "plots"},
    {"report", "reproduce", "study"},
    {"cli"},
    {"__init__"},
]
"""From the bottom up: a module may import only from its own layer or the ones below
(reference, the independent solver, uses no model code: scene, errors and newton's
FastFunction evaluator only)."""


def _imports(path: pathlib.Path):
    """(module imported, names imported, line) for every intra-package import, lazy ones too."""
    tree = ast.parse(path.read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.level == 1:
            if node.module is None:       # from . import x
                for a in node.names:
                    yield a.name, [], node.lineno
            else:
                yield node.module.split(".")[0], [a.name for a in node.names], node.lineno
        elif isinstance(node, ast.ImportFrom) and (node.module or "").startswith("rodnlp"):
            yield (node.module.split(".") + ["__init__"])[1], [a.name for a in node.names], node.lineno


def _graph():
    return {p.stem: list(_imports(p)) for p in PKG.glob("*.py")}


def test_no_import_cycles():
    g = {m: {i for i, _, _ in imps if i != m} for m, imps in _graph().items()}
    seen, stack = set(), []

    def visit(m):
        if m in stack:
            cycle = stack[stack.index(m):] + [m]
            pytest.fail("import cycle: " + " -> ".join(cycle))
        if m in seen:
            return
        stack.append(m)
        for n in g.get(m, ()):
            if n != "__init__":
                visit(n)
        stack.pop()
        seen.add(m)

    for m in g:
        visit(m)


def test_layers_point_down():
    level = {m: k for k, layer in enumerate(LAYERS) for m in layer}
    assert set(level) >= {p.stem for p in PKG.glob("*.py")}, "every module has a layer"
    bad = [f"{m} (layer {level[m]}) imports {i} (layer {level[i]}) at line {line}"
           for m, imps in _graph().items() for i, _, line in imps
           if i in level and level[i] > level[m]]
    assert not bad, "\n".join(bad)


def test_no_private_names_cross_modules():
    bad = [f"{m}:{line} imports {n} from {i}" for m, imps in _graph().items()
           for i, names, line in imps for n in names if n.startswith("_")]
    assert not bad, "\n".join(bad)
    # nor private attributes of another module or of objects it does not own, e.g. tr._x
    for p in PKG.glob("*.py"):
        tree = ast.parse(p.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and node.attr.startswith("_") and \
                    not node.attr.startswith("__") and isinstance(node.value, ast.Name) and \
                    node.value.id not in ("self", "cls"):
                pytest.fail(f"{p.name}:{node.lineno} uses the private {node.value.id}.{node.attr}")


def test_public_face():
    doc = rodnlp.__doc__
    for name in rodnlp.__all__:
        assert hasattr(rodnlp, name), name
        if not name.startswith("__"):
            assert name in doc, f"{name} is exported but not listed in rodnlp's docstring"
            obj = getattr(rodnlp, name)
            if callable(obj):
                assert obj.__doc__, f"{name} has no docstring"
