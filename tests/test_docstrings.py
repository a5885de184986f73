"""Every public function and class documents exactly the parameters it takes.

In the spirit of python-control's ``control/tests/docstrings_test.py``: each
docstring is parsed with ``numpydoc.docscrape`` and compared with the object's
signature, so a parameter added, renamed or removed without its documentation
fails here. Checked, for every function and class of ``pwlcomp.__all__`` and
of the ``__all__`` of the modules in :data:`MODULES` (and for the public
methods a class defines itself):

* there is a docstring with a one-line summary;
* every parameter of the signature is under ``Parameters`` (``self``/``cls``
  excluded; ``*args`` as ``*args`` and ``**kwargs`` as ``**kwargs``), with a
  type (``name : type``; the starred ones may omit it);
* every name under ``Parameters`` is in the signature (no stale entries);
* a function that returns a value (a ``return <value>`` in its own body) has a
  ``Returns`` section, and one that raises (a ``raise`` in its own body, or in
  the ``__init__``/``__post_init__`` a class defines) has a ``Raises`` section;
* numpydoc parses the docstring without a warning (a malformed section).

:func:`docstring_problems` does the checking; the last tests plant an
undocumented parameter, a stale one and a missing section in local objects to
show that it catches them.
"""

from __future__ import annotations

import ast
import dataclasses
import enum
import importlib
import inspect
import textwrap
import warnings

import numpydoc.docscrape as npd
import pytest

import pwlcomp


#: modules whose ``__all__`` is checked besides ``pwlcomp.__all__``
def _all_modules() -> tuple[str, ...]:
    """Every module of the package (a new module is checked without being listed)."""
    import pkgutil

    import pwlcomp

    names = [m.name for m in pkgutil.walk_packages(pwlcomp.__path__, "pwlcomp.")
             if m.name != "pwlcomp.__main__"]
    return tuple(sorted(names))


#: the modules whose ``__all__`` is checked: all of them
MODULES = _all_modules()


# --------------------------------------------------------------------------
# what is checked
# --------------------------------------------------------------------------
def _ours(obj) -> bool:
    return (inspect.isfunction(obj) or inspect.isclass(obj)) and (
        getattr(obj, "__module__", "") or "").split(".")[0] == "pwlcomp"


def _methods(cls):
    """``(name, function, kind)`` of the public methods of ``cls``: those it defines
    and those it inherits from a private pwlcomp base (``_PiecewiseMap``), which
    nothing else would check."""
    done = set()
    for base in cls.__mro__:
        if base is not cls and not (_ours(base) and base.__name__.startswith("_")):
            continue
        for name, attr in vars(base).items():
            if (name.startswith("_") and name != "__call__") or name in done:
                continue
            done.add(name)
            if isinstance(attr, staticmethod):
                yield name, attr.__func__, "static"
            elif isinstance(attr, classmethod):
                yield name, attr.__func__, "classmethod"
            elif inspect.isfunction(attr):
                yield name, attr, "method"


def public_objects() -> dict[str, tuple]:
    """``qualified name -> (object, kind, owner class or None)``, each object once."""
    found: dict[str, tuple] = {}
    seen: set[int] = set()

    def add(label, obj):
        if not _ours(obj) or id(obj) in seen:
            return
        seen.add(id(obj))
        found[label] = (obj, "class" if inspect.isclass(obj) else "function", None)
        if inspect.isclass(obj):
            for name, func, kind in _methods(obj):
                if id(func) not in seen:
                    seen.add(id(func))
                    found[f"{label}.{name}"] = (func, kind, obj)

    for name in pwlcomp.__all__:
        add(f"pwlcomp.{name}", getattr(pwlcomp, name))
    for modname in MODULES:
        mod = importlib.import_module(modname)
        for name in mod.__all__:
            add(f"{modname}.{name}", getattr(mod, name))
    return found


def _signature_names(obj, kind, owner) -> list[str] | None:
    """Parameter names as numpydoc writes them (``*args``, ``**kwargs``), or None
    for a class whose construction is not its own (an exception or warning that
    only inherits ``BaseException``'s)."""
    if kind == "class":
        if issubclass(obj, enum.Enum):  # members, not constructor arguments
            return None
        if issubclass(obj, BaseException) and "__init__" not in vars(obj):
            return None
        sig = inspect.signature(obj)
        params = list(sig.parameters.values())
    else:
        params = list(inspect.signature(obj).parameters.values())
        if kind in ("method", "classmethod") and params:
            params = params[1:]  # self / cls
    names = []
    for p in params:
        if p.kind is inspect.Parameter.VAR_POSITIONAL:
            names.append(f"*{p.name}")
        elif p.kind is inspect.Parameter.VAR_KEYWORD:
            names.append(f"**{p.name}")
        else:
            names.append(p.name)
    return names


def _own_statements(func) -> list[ast.AST]:
    """The AST nodes of ``func``'s own body (nested functions, lambdas and classes
    left out: their returns and raises are not ``func``'s)."""
    try:
        source = textwrap.dedent(inspect.getsource(func))
    except (OSError, TypeError):
        return []
    tree = ast.parse(source)
    fdef = tree.body[0]
    nodes, stack = [], list(fdef.body)
    while stack:
        node = stack.pop()
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda, ast.ClassDef)):
            continue
        nodes.append(node)
        stack.extend(ast.iter_child_nodes(node))
    return nodes


def _returns_value(func) -> bool:
    return any(isinstance(n, ast.Return) and n.value is not None
               and not (isinstance(n.value, ast.Constant) and n.value.value is None)
               for n in _own_statements(func))


def _raises(func) -> bool:
    """A ``raise`` with an exception (a bare re-raise passes someone else's on)."""
    return any(isinstance(n, ast.Raise) and n.exc is not None for n in _own_statements(func))


def _documented_names(doc) -> tuple[list[str], list[str]]:
    """Names under Parameters (``a, b : float`` is two) and those without a type."""
    names, untyped = [], []
    for p in doc["Parameters"]:
        parts = [s.strip() for s in p.name.split(",") if s.strip()]
        names += parts
        if not p.type.strip():
            untyped += [s for s in parts if not s.startswith("*")]
    return names, untyped


def docstring_problems(obj, kind: str = "function", owner=None) -> list[str]:
    """What is wrong with the docstring of ``obj`` (an empty list if nothing).

    Parameters
    ----------
    obj : function or class
        The object to check.
    kind : {'function', 'method', 'classmethod', 'static', 'class'}
        How it is called: a method's first parameter (``self``/``cls``) is not
        documented.
    owner : type, optional
        The class that defines the method (for an inherited docstring).

    Returns
    -------
    list of str
    """
    target = getattr(owner, obj.__name__) if owner is not None else obj
    docstring = inspect.getdoc(target)
    if not docstring:
        return ["no docstring"]
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        doc = (npd.ClassDoc(obj, doc=docstring, config={"show_class_members": False})
               if kind == "class" else npd.FunctionDoc(target, doc=docstring))
    problems = [f"numpydoc: {w.message}" for w in caught]
    if not "".join(doc["Summary"]).strip():
        problems.append("no one-line summary")
    expected = _signature_names(obj, kind, owner)
    documented, untyped = _documented_names(doc)
    if expected is not None:
        problems += [f"parameter {n!r} is not documented" for n in expected
                     if n not in documented]
        problems += [f"documented parameter {n!r} is not in the signature" for n in documented
                     if n not in expected]
    problems += [f"parameter {n!r} has no type ('{n} : type')" for n in untyped]
    if kind == "class":
        bodies = [vars(obj)[m] for m in ("__init__", "__post_init__") if m in vars(obj)]
    else:
        bodies = [obj]
        if _returns_value(obj) and not doc["Returns"] and not doc["Yields"]:
            problems.append("returns a value but has no Returns section")
    if any(_raises(b) for b in bodies) and not doc["Raises"]:
        problems.append("raises but has no Raises section")
    return problems


# --------------------------------------------------------------------------
# the tests
# --------------------------------------------------------------------------
OBJECTS = public_objects()


def test_the_public_api_is_all_checked():
    """Every name of ``pwlcomp.__all__`` that is a function or class is checked."""
    missing = [n for n in pwlcomp.__all__ if _ours(getattr(pwlcomp, n))
               and not any(o is getattr(pwlcomp, n) for o, _, _ in OBJECTS.values())]
    assert missing == []
    assert len(OBJECTS) > 150  # the modules' __all__ and the methods too


@pytest.mark.parametrize("label", sorted(OBJECTS))
def test_docstring_documents_the_signature(label):
    obj, kind, owner = OBJECTS[label]
    assert docstring_problems(obj, kind, owner) == []


# -- the test of the test: planted mistakes must be caught ------------------
def _planted(a, b, *rest, **extra):
    """Planted function with a gap in its documentation.

    Parameters
    ----------
    a : int
        Documented.
    c : int
        Not a parameter (stale).
    """
    if a < 0:
        raise ValueError("a must be >= 0")
    return a + b


def _clean(a, *rest, **extra):
    """A correctly documented function.

    Parameters
    ----------
    a : int
        The first.
    *rest
        More positional values.
    **extra
        Keyword values.

    Returns
    -------
    int
    """
    return a


def test_the_check_catches_an_undocumented_parameter():
    problems = docstring_problems(_planted)
    assert "parameter 'b' is not documented" in problems
    assert "parameter '*rest' is not documented" in problems
    assert "parameter '**extra' is not documented" in problems
    assert "documented parameter 'c' is not in the signature" in problems
    assert "returns a value but has no Returns section" in problems
    assert "raises but has no Raises section" in problems
    assert docstring_problems(_clean) == []


def test_the_check_catches_an_undocumented_field_and_a_missing_type():
    @dataclasses.dataclass(frozen=True)
    class Planted:
        """A dataclass whose second field is undocumented.

        Parameters
        ----------
        x
            No type given.
        """

        x: float = 0.0
        y: float = 1.0

    problems = docstring_problems(Planted, "class")
    assert problems == ["parameter 'y' is not documented",
                        "parameter 'x' has no type ('x : type')"]


def test_the_check_sees_a_method_and_a_missing_docstring():
    class Planted:
        """A class with an undocumented method."""

        def scale(self, factor):
            return factor

    assert docstring_problems(Planted.scale, "method", Planted) == ["no docstring"]
    assert docstring_problems(lambda x: x) == ["no docstring"]
