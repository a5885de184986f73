"""The shape of the house: its folders are its layers, sizes, where actuator kinds are known.

These are the structural promises of ARCHITECTURE.md, checked on the source as
text (``ast``), so a change that breaks one fails here with the file and line:
no import cycle; a folder imports only the folders below it (:data:`LAYERS`,
the same order as ARCHITECTURE.md's table and the API reference's contents);
no module over 600 lines; no public name that is also a module.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import pwlcomp

PACKAGE = Path(pwlcomp.__file__).parent
SOURCES = sorted(PACKAGE.rglob("*.py"))
#: largest module and function body (lines): issue 19's and issue 10's limits
MAX_MODULE_LINES = 600
MAX_FUNCTION_BODY = 100
#: the layers, bottom up: each a folder of the package (the foundations are the
#: package's own private modules and ``errors``); a module may import only from its
#: own layer and the layers before it
LAYERS = (
    ("foundations", ("_version", "_validate", "_jit", "_io", "_lazy", "_stop", "errors", "_mpl")),
    ("nonlinearity", ("nonlinearity",)),
    ("params", ("params",)),
    ("signals", ("signals",)),
    ("blocks", ("blocks",)),
    ("compensators", ("compensators",)),
    ("loops", ("loops",)),
    ("analysis", ("analysis",)),
    ("simulation", ("simulation",)),
    ("identification", ("identification",)),
    ("studies", ("studies",)),
    ("export", ("export",)),
    ("reproduction", ("reproduction",)),
    ("interface", ("cli", "__main__", "")),
)
#: the actuator kinds: only nonlinearity.py may name them in a type test
ACTUATOR_KINDS = {"PiecewiseLinear", "DeadZone", "Saturation", "Backlash"}


def _module_name(path: Path) -> str:
    rel = path.relative_to(PACKAGE.parent).with_suffix("")
    parts = list(rel.parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _imports(path: Path) -> set[str]:
    """Every pwlcomp module ``path`` imports, deferred (in-function) imports included."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    me = _module_name(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            out |= {a.name for a in node.names if a.name.startswith("pwlcomp")}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")
                base = base[: len(base) - node.level + 1]
                mod = ".".join(base + ([node.module] if node.module else []))
            else:
                mod = node.module or ""
            if not mod.startswith("pwlcomp"):
                continue
            for a in node.names:  # "from . import fused" imports a module
                sub = f"{mod}.{a.name}"
                out.add(sub if any(_module_name(p) == sub for p in SOURCES) else mod)
    out.discard(me)
    return out


def _graph() -> dict[str, set[str]]:
    modules = {_module_name(p): p for p in SOURCES}
    graph = {}
    for name, path in modules.items():
        deps = set()
        for m in _imports(path):
            while m not in modules and "." in m:  # a name imported from a module
                m = m.rpartition(".")[0]
            if m in modules and m != name:
                deps.add(m)
        graph[name] = deps
    return graph


def _cycle(graph):
    """One import cycle as a list of modules, or None."""
    state = {}

    def visit(n, stack):
        state[n] = "open"
        stack.append(n)
        for d in sorted(graph[n]):
            if d == "pwlcomp":  # every module's package; importing it is not a layer
                continue
            if state.get(d) == "open":
                return stack[stack.index(d):] + [d]
            if d not in state:
                found = visit(d, stack)
                if found:
                    return found
        stack.pop()
        state[n] = "done"
        return None

    for n in sorted(graph):
        if n not in state:
            found = visit(n, [])
            if found:
                return found
    return None


def test_no_import_cycle():
    assert _cycle(_graph()) is None


def test_the_cycle_finder_finds_a_planted_cycle():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}
    assert _cycle(graph) == ["a", "b", "c", "a"]


def _layer(module: str) -> int:
    """The index in :data:`LAYERS` of a pwlcomp module (by its first name)."""
    first = module.split(".")[1] if "." in module else ""
    for i, (_, tops) in enumerate(LAYERS):
        if first in tops:
            return i
    raise AssertionError(f"{module} is in no layer of LAYERS: add its folder there")


def _arrows_up(graph):
    return sorted((m, d) for m, deps in graph.items() for d in deps
                  if d != "pwlcomp" and _layer(d) > _layer(m))


def test_every_module_is_in_a_layer_and_no_arrow_runs_up():
    graph = _graph()
    for m in graph:
        _layer(m)
    assert _arrows_up(graph) == []


def test_the_layer_check_finds_a_planted_arrow_up():
    graph = {"pwlcomp.params.paper": {"pwlcomp.simulation.driver"},
             "pwlcomp.simulation.driver": {"pwlcomp.params.paper"}}
    assert _arrows_up(graph) == [("pwlcomp.params.paper", "pwlcomp.simulation.driver")]


def test_the_layers_are_the_folders_and_the_docs_contents():
    """Every folder of the package is a layer, and the API reference lists them in order."""
    folders = {p.name for p in PACKAGE.iterdir() if (p / "__init__.py").is_file()}
    layered = {t for _, tops in LAYERS for t in tops}
    assert folders <= layered
    index = (PACKAGE.parent / "docs" / "api" / "index.rst").read_text(encoding="utf-8")
    toc = index.split(":caption:", 1)[1].split()[1:]
    # (the interface, the cli package, has its own page: docs/cli.rst)
    folder_order = [name for name, tops in LAYERS if tops[0] in folders and name != "interface"]
    assert [n for n in toc if n in folder_order] == folder_order


def test_the_run_guard_is_below_both_backends():
    graph = _graph()
    assert "pwlcomp.simulation.guard" in graph["pwlcomp.simulation.fused.continuous"]
    assert "pwlcomp.simulation.driver" not in graph["pwlcomp.simulation.fused.continuous"]
    assert graph["pwlcomp.simulation.guard"] <= {"pwlcomp._validate", "pwlcomp.errors"}


def test_no_public_name_is_also_a_module():
    """``pwlcomp.export_c`` was a module, so ``pc.export_c(cfg, out)`` failed; no layer's
    public name (its ``__all__``) may be the name of one of its modules."""
    import importlib.util

    clashes = []
    for face in pwlcomp.FACES:
        layer = __import__(f"pwlcomp.{face}", fromlist=["__all__"])
        clashes += [f"pwlcomp.{face}.{n}" for n in layer.__all__
                    if (PACKAGE / face).is_dir()
                    and importlib.util.find_spec(f"pwlcomp.{face}.{n}") is not None]
    clashes += [f"pwlcomp.{n}" for n in pwlcomp.__all__
                if importlib.util.find_spec(f"pwlcomp.{n}") is not None]
    assert clashes == []


@pytest.mark.parametrize("path", SOURCES, ids=lambda p: str(p.relative_to(PACKAGE)))
def test_module_and_function_sizes(path):
    text = path.read_text(encoding="utf-8")
    assert len(text.splitlines()) <= MAX_MODULE_LINES
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(
                    getattr(body[0], "value", None), ast.Constant) and isinstance(
                    body[0].value.value, str):
                body = body[1:]  # the docstring is not body
            if body:
                n = body[-1].end_lineno - body[0].lineno + 1
                assert n <= MAX_FUNCTION_BODY, f"{path.name}:{node.lineno} {node.name}: {n}"


def _type_tests(path: Path):
    """``(line, name)`` of every actuator kind named in isinstance/type(...) tests."""
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Call) and getattr(node.func, "id", None) in (
                "isinstance", "issubclass"):
            names = {n.id for n in ast.walk(node.args[1]) if isinstance(n, ast.Name)}
            found += [(node.lineno, k) for k in names & ACTUATOR_KINDS]
        if isinstance(node, ast.Compare):  # type(x).__name__ == "Backlash"
            consts = {c.value for c in ast.walk(node) if isinstance(c, ast.Constant)}
            found += [(node.lineno, k) for k in consts & ACTUATOR_KINDS]
    return found


def test_actuator_kinds_are_asked_not_tested():
    offenders = {str(p.relative_to(PACKAGE)): _type_tests(p) for p in SOURCES
                 if "nonlinearity" not in p.relative_to(PACKAGE).parts[:1]}
    assert {k: v for k, v in offenders.items() if v} == {}


def test_the_type_test_finder_finds_a_planted_test(tmp_path):
    planted = tmp_path / "planted.py"
    planted.write_text("def f(a):\n    return isinstance(a, (Backlash, int))\n")
    assert _type_tests(planted) == [(2, "Backlash")]
