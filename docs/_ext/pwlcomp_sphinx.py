"""Local Sphinx extension of the pwlcomp docs.

* ``pwlcomp.simulate`` and the other public names of ``pwlcomp.__all__`` are
  documented where they are defined (``pwlcomp.simulation.driver.simulate``); a
  cross-reference to the public name (``:func:`pwlcomp.simulate```), to a
  name a package re-exports (``pwlcomp.reproduction.reproduce``) or to a
  name the docstring's module imports (``:class:`SimulationError``` in
  ``pwlcomp.simulation``) is resolved to that entry, the way Python would
  find the object.
* A private base class (``_PiecewiseMap``) is shown as its public base.
* ``.. pwlcomp-public-api::`` lists ``pwlcomp.__all__`` (a table of the
  functions and classes with their one-line summaries and defining modules,
  then the constants), so the list cannot drift from the package.
* ``.. pwlcomp-cli-help:: [SUBCOMMAND]`` inserts the ``--help`` text of the
  ``pwlcomp`` command, produced by its own argument parser at build time.
* Every module of the package must appear in the API reference: a module
  without an ``automodule`` is a build warning (an error with ``-W``).
* ``:readme:`Section``` in a docstring links the README's section of that title on
  the landing page (which includes README.md); a title the README does not have is a
  build warning, so a renamed section cannot leave a dead pointer behind. In
  ``help()`` the role reads as plain text.
"""

from __future__ import annotations

import contextlib
import importlib
import inspect
import io
import os
import pkgutil
import re
from pathlib import Path

from docutils import nodes
from docutils.statemachine import StringList
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective

import pwlcomp

logger = logging.getLogger(__name__)

#: modules that need no reference page (``python -m pwlcomp`` only)
UNDOCUMENTED_MODULES = {"pwlcomp.__main__"}


def _modules() -> list[str]:
    names = ["pwlcomp"]
    for info in pkgutil.walk_packages(pwlcomp.__path__, "pwlcomp."):
        names.append(info.name)
    return sorted(n for n in names if n not in UNDOCUMENTED_MODULES)


def _import(dotted: str):
    """The object ``dotted`` names (a module, then attributes), and its parent."""
    parts = dotted.split(".")
    for i in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:i]))
        except ImportError:
            continue
        parent = None
        try:
            for attr in parts[i:]:
                parent, obj = obj, getattr(obj, attr)
        except AttributeError:
            return None, None
        return obj, parent
    return None, None


def _canonical_names(dotted: str) -> list[str]:
    """Where the object ``dotted`` names may be documented (most likely first)."""
    obj, parent = _import(dotted)
    if obj is None or parent is None:
        return []
    last = dotted.rsplit(".", 1)[-1]
    names = []
    module, qualname = getattr(obj, "__module__", None), getattr(obj, "__qualname__", None)
    if (inspect.isclass(obj) or inspect.isfunction(obj)) and isinstance(module, str) \
            and module.startswith("pwlcomp") and qualname:
        names.append(f"{module}.{qualname}")
    if inspect.ismodule(parent):  # data re-exported by a module: where it is defined
        for modname in _modules():
            if getattr(importlib.import_module(modname), last, None) is obj:
                names.append(f"{modname}.{last}")
    elif inspect.isclass(parent):  # a member, maybe inherited: its class's entry
        names += [f"{c}.{last}" for c in _canonical_names(dotted.rsplit(".", 1)[0])]
    return list(dict.fromkeys(n for n in names if n != dotted))


def resolve_python_name(app, env, node, contnode):
    """``missing-reference``: find the object as Python would, link its entry."""
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "").lstrip("~.")
    if target.startswith("pwlcomp.") or target == "pwlcomp":
        tried = [target]
    else:  # relative to the docstring's module, its packages, then pwlcomp
        module = node.get("py:module") or "pwlcomp"
        scopes = module.split(".")
        tried = [".".join(scopes[:i] + [target]) for i in range(len(scopes), 0, -1)]
    domain = env.get_domain("py")
    for dotted in tried:
        for name in _canonical_names(dotted):
            for role in (node["reftype"], "obj"):
                found = domain.resolve_xref(env, node["refdoc"], app.builder, role, name,
                                            node, contnode)
                if found is not None:
                    return found
    return None


def public_bases(app, name, obj, options, bases):
    """``autodoc-process-bases``: a private pwlcomp base is shown as its public base."""
    for i, base in enumerate(bases):
        if isinstance(base, type) and base.__name__.startswith("_") \
                and base.__module__.startswith("pwlcomp"):
            bases[i] = next(c for c in base.__mro__[1:] if not c.__name__.startswith("_"))


def _summary(obj) -> str:
    """The numpydoc summary: the docstring's first paragraph, on one line."""
    doc = inspect.getdoc(obj) or ""
    return " ".join(doc.split("\n\n", 1)[0].split())


class PublicApi(SphinxDirective):
    """``pwlcomp.__all__`` as a table (functions, classes) and a list (data)."""

    has_content = False

    def run(self):
        lines = [".. list-table::", "   :header-rows: 1", "   :widths: 22 60 18", "",
                 "   * - name", "     - summary", "     - defined in"]
        data = []
        for name in pwlcomp.__all__:
            obj = getattr(pwlcomp, name)
            if not (inspect.isclass(obj) or callable(obj)):
                data.append(name)
                continue
            role = "class" if inspect.isclass(obj) else "func"
            lines += [f"   * - :{role}:`~pwlcomp.{name}`", f"     - {_summary(obj)}",
                      f"     - :mod:`{obj.__module__}`"]
        lines += ["", "Constants:", ""]
        for name in data:
            lines.append(f"* :data:`pwlcomp.{name}` = ``{getattr(pwlcomp, name)!r}``")
        node = nodes.section()
        node.document = self.state.document
        self.state.nested_parse(StringList(lines, source="pwlcomp.__all__"),
                                self.content_offset, node)
        return node.children


class CliHelp(SphinxDirective):
    """The ``--help`` text of ``pwlcomp`` or of one of its subcommands."""

    optional_arguments = 1

    def run(self):
        from pwlcomp.cli import build_parser  # noqa: PLC0415

        argv = [*self.arguments, "--help"]
        out = io.StringIO()
        old = os.environ.get("COLUMNS")
        os.environ["COLUMNS"] = "88"  # argparse wraps to the terminal's width
        try:
            with contextlib.redirect_stdout(out), contextlib.suppress(SystemExit):
                build_parser().parse_args(argv)
        finally:
            if old is None:
                os.environ.pop("COLUMNS", None)
            else:
                os.environ["COLUMNS"] = old
        text = out.getvalue().rstrip()
        if not text:
            raise self.error(f"pwlcomp {' '.join(argv)} printed nothing")
        block = nodes.literal_block(text, text)
        block["language"] = "text"
        return [block]


def _slug(title: str) -> str:
    """The anchor myst gives a heading (GitHub's rule: lower case, punctuation dropped)."""
    text = re.sub(r"[^\w\- ]", "", title.strip().lower())
    return text.replace(" ", "-")


def readme_sections() -> dict[str, str]:
    """``{slug: title}`` of every ``##``/``###`` heading of README.md."""
    readme = Path(pwlcomp.__file__).resolve().parent.parent / "README.md"
    titles = re.findall(r"^#{2,3} (.+)$", readme.read_text(encoding="utf-8"), re.MULTILINE)
    return {_slug(t): t for t in titles}


def readme_role(name, rawtext, text, lineno, inliner, options=None, content=None):
    """``:readme:`Reliability``` -> a link to that README section on the landing page."""
    env = inliner.document.settings.env
    sections = readme_sections()
    slug = _slug(text)
    if slug not in sections:
        msg = inliner.reporter.warning(
            f"README.md has no section {text!r} (sections: {', '.join(sections.values())})",
            line=lineno)
        return [nodes.literal(rawtext, f"README, {text}")], [msg]
    uri = env.app.builder.get_relative_uri(env.docname, "index") + "#" + slug
    return [nodes.reference(rawtext, f"README, {sections[slug]}", refuri=uri)], []


def check_module_coverage(app, env):
    """Warn for each pwlcomp module that no page documents with ``automodule``."""
    documented = set(env.get_domain("py").modules)
    for name in _modules():
        if name not in documented:
            logger.warning(
                "module %s is not in the API reference: add '.. automodule:: %s' to a "
                "page of docs/api/ (or list it in UNDOCUMENTED_MODULES of "
                "docs/_ext/pwlcomp_sphinx.py)", name, name, type="pwlcomp", subtype="api")


def skip_namedtuple_fields(app, what, name, obj, skip, options):
    """The fields of a NamedTuple are documented under its Parameters."""
    doc = getattr(obj, "__doc__", None) or ""
    if doc.startswith("Alias for field number"):
        return True
    return None


def setup(app):
    app.connect("missing-reference", resolve_python_name)
    app.connect("autodoc-process-bases", public_bases)
    app.connect("env-check-consistency", check_module_coverage)
    app.connect("autodoc-skip-member", skip_namedtuple_fields)
    app.add_directive("pwlcomp-public-api", PublicApi)
    app.add_directive("pwlcomp-cli-help", CliHelp)
    app.add_role("readme", readme_role)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
