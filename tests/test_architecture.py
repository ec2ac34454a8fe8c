"""The package's shape: a few package-level layers that data flows through (scene -> model ->
discretisation -> solution -> analysis -> files), imports only downward, no private names
across modules, modules and functions a reader can hold, and a public face that exports
what its docstring lists."""

import ast
import pathlib

import pytest

import rodnlp

PKG = pathlib.Path(rodnlp.__file__).parent

LAYERS = [
    {"errors", "checks", "limits", "lazy", "options", "output", "output_lock", "private", "targets", "version", "columns",
     "htmlrepr"},
    {"model"},
    {"numerics"},
    {"results"},
    {"analysis"},
    {"io", "testing", "plot"},
    {"paper"},
    {"cli", "cli_parser", "cli_checks"},
    {"__init__"},
]
"""From the bottom up: the top-level unit (a package or a module of ``rodnlp/``) a module
belongs to may import only from its own unit or units of lower layers.

* leaves: errors and statuses, the argument checkers, documented limits, options, lazy imports, output targets and
  row writers;
* model: scenes, specimens, the equations and their variants, the layout of states and
  parameters (no mesh, no solver);
* numerics: collocation, the condensed Newton, one verified point, scalar searches;
* results: the types every analysis returns (Equilibrium, Branch, SpecialPoint, ...);
* analysis: forward solves, continuation, stability, sensitivities, bifurcations, design;
* io (TOML files, studies, reports), plot (the figures) and testing (the independent reference solver,
  the fuzz campaign; not the public API);
* paper: the reproduction of the paper; cli: the command line; ``__init__``: the public face.
"""

REFERENCE_MAY_IMPORT = {"errors", "model.scene", "numerics.newton", "numerics.cache"}
"""The independent solver uses no model equations: only scenes, errors and the fast
evaluator of CasADi functions."""

MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 100


def _modules():
    return sorted(p for p in PKG.rglob("*.py"))


def _name(path: pathlib.Path) -> str:
    """Dotted name inside the package, e.g. ``numerics.newton`` (``__init__`` for the top)."""
    parts = path.relative_to(PKG).with_suffix("").parts
    if parts[-1] == "__init__" and len(parts) > 1:
        parts = parts[:-1]
    return ".".join(parts)


def _package_of(path: pathlib.Path) -> list[str]:
    parts = list(path.relative_to(PKG).parts[:-1])
    return parts


def _imports(path: pathlib.Path):
    """(dotted module imported, names imported, line) for every intra-package import."""
    tree = ast.parse(path.read_text())
    pkg = _package_of(path)
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom):
            if node.level:
                base = pkg[: len(pkg) - (node.level - 1)]
                mod = base + (node.module.split(".") if node.module else [])
            elif (node.module or "").startswith("rodnlp"):
                mod = node.module.split(".")[1:]
            else:
                continue
            if node.module is None:                  # from . import x: x is a module
                for a in node.names:
                    yield ".".join(mod + [a.name]), [], node.lineno
            else:
                yield ".".join(mod) or "__init__", [a.name for a in node.names], node.lineno
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.startswith("rodnlp."):
                    yield a.name.split(".", 1)[1], [], node.lineno


def _unit(dotted: str) -> str:
    return dotted.split(".")[0] if dotted else "__init__"


def _plot_methods(path: pathlib.Path) -> set[int]:
    """Lines of the imports inside methods named ``plot``: a result's ``.plot()`` draws itself
    with :mod:`rodnlp.plot`, imported when called (the one upward import allowed)."""
    lines = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.FunctionDef) and node.name == "plot":
            lines |= {n.lineno for n in ast.walk(node) if isinstance(n, (ast.Import, ast.ImportFrom))}
    return lines


def test_layers_point_down():
    level = {m: k for k, layer in enumerate(LAYERS) for m in layer}
    units = {_unit(_name(p)) for p in _modules()}
    assert units <= set(level), f"units without a layer: {units - set(level)}"
    bad = []
    for p in _modules():
        me = _unit(_name(p))
        lazy_plot = _plot_methods(p)
        for mod, names, line in _imports(p):
            other = _unit(mod)
            if line in lazy_plot and (other == "plot" or (mod == "__init__" and names == ["plot"])):
                continue
            if other in level and level[other] > level[me]:
                bad.append(f"{_name(p)} ({me}, layer {level[me]}) imports {mod} (layer {level[other]}) "
                           f"at line {line}")
    assert not bad, "\n".join(bad)


def test_no_import_cycles_between_modules():
    # each module's plot-method lines parsed once (not once per import: that took 5 s of CPU)
    graph = {_name(p): {m for m, _, line in _imports(p) if line not in lazy}
             for p in _modules() for lazy in [_plot_methods(p)]}
    seen, stack = set(), []

    def visit(m):
        if m in stack:
            pytest.fail("import cycle: " + " -> ".join(stack[stack.index(m):] + [m]))
        if m in seen or m not in graph:
            return
        stack.append(m)
        for n in graph[m]:
            if n != "__init__" and not (m.startswith(n + ".") or n == m):
                visit(n)
        stack.pop()
        seen.add(m)

    for m in graph:
        visit(m)


def test_reference_solver_is_independent():
    ref = PKG / "testing" / "reference.py"
    used = {m for m, _, _ in _imports(ref)}
    assert used <= REFERENCE_MAY_IMPORT, used - REFERENCE_MAY_IMPORT


def test_no_private_names_cross_modules():
    bad = [f"{_name(p)}:{line} imports {n} from {m}" for p in _modules()
           for m, names, line in _imports(p) for n in names if n.startswith("_")]
    assert not bad, "\n".join(bad)
    # nor private attributes of another module or of objects it does not own, e.g. tr._x
    for p in _modules():
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.Attribute) and node.attr.startswith("_") and \
                    not node.attr.startswith("__") and isinstance(node.value, ast.Name) and \
                    node.value.id not in ("self", "cls"):
                pytest.fail(f"{_name(p)}:{node.lineno} uses the private {node.value.id}.{node.attr}")


def test_sizes_a_reader_can_hold():
    long_modules = [f"{_name(p)}: {n} lines" for p in _modules()
                    if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES]
    long_functions = [f"{_name(p)}:{node.lineno} {node.name}: {node.end_lineno - node.lineno + 1} lines"
                      for p in _modules() for node in ast.walk(ast.parse(p.read_text()))
                      if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef))
                      and node.end_lineno - node.lineno + 1 > MAX_FUNCTION_LINES]
    assert not long_modules and not long_functions, "\n".join(long_modules + long_functions)


def test_no_function_shadows_a_module():
    """``rodnlp.stability`` is the function, not a module; no public name of the package is
    also one of its modules."""
    units = {_unit(_name(p)) for p in _modules()}
    clash = [n for n in rodnlp.__all__ if n in units]
    assert not clash, clash


def test_public_face():
    doc = rodnlp.__doc__
    for name in rodnlp.__all__:
        assert hasattr(rodnlp, name), name
        if not name.startswith("__"):
            assert name in doc, f"{name} is exported but not listed in rodnlp's docstring"
            obj = getattr(rodnlp, name)
            if callable(obj):
                assert obj.__doc__, f"{name} has no docstring"
