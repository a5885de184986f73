"""Sphinx configuration of the pwlcomp documentation.

Build (warnings are errors; no network needed)::

    pip install ".[docs]"
    python -m sphinx -W --keep-going -b html docs /tmp/docs-out

The API reference is autodoc + numpydoc over the installed package; the
tutorials are ``tutorials/*.ipynb`` rendered by myst-nb from their saved
outputs, never executed (``nb_execution_mode = "off"``); the landing page
includes ``README.md`` itself.
"""

from __future__ import annotations

import filecmp
import shutil
import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT))  # document this checkout's pwlcomp
sys.path.insert(0, str(DOCS / "_ext"))

import pwlcomp  # noqa: E402

# -- the tutorials: Sphinx reads sources only under docs/, so the notebooks
# are copied into docs/tutorials/ (git-ignored; edit the ones in tutorials/).
# A copy is refreshed only when it differs, so incremental builds stay cheap.
_NB_DIR = DOCS / "tutorials"
_NB_DIR.mkdir(exist_ok=True)
_notebooks = sorted((ROOT / "tutorials").glob("*.ipynb"))
for _nb in _notebooks:
    _copy = _NB_DIR / _nb.name
    if not _copy.exists() or not filecmp.cmp(_nb, _copy, shallow=False):
        shutil.copy2(_nb, _copy)
for _stale in _NB_DIR.glob("*.ipynb"):  # a notebook removed from tutorials/
    if not (ROOT / "tutorials" / _stale.name).exists():
        _stale.unlink()

# -- project ----------------------------------------------------------------
project = "pwlcomp"
author = "the pwlcomp developers"
copyright = "2026, the pwlcomp developers"
release = version = pwlcomp.__version__

extensions = [
    "sphinx.ext.autodoc",
    "numpydoc",
    "myst_nb",          # Markdown (README.md) and notebooks; includes myst-parser
    "pwlcomp_sphinx",   # docs/_ext: public-name links, CLI help, module coverage
]

exclude_patterns = ["_build", "**.ipynb_checkpoints"]
root_doc = "index"
highlight_language = "none"  # a docstring's :: block is a diagram or TOML, not Python

# Every cross-reference must resolve: a renamed function or a typo in a
# docstring's :func:`...` is a build error. Names outside pwlcomp are not
# documented here (intersphinx is off: the build has no network).
nitpicky = True
nitpick_ignore_regex = [
    (r"py:.*", r"(numpy|np|scipy|control|ct|matplotlib|concurrent|dask|pathlib|os|enum|"
               r"argparse|typing|collections|tomllib|numbers|dataclasses)(\..*)?"),
    # private names are not documented, by design (a docstring may still name one)
    (r"py:.*", r"(.*\.)?_[A-Za-z]\w*"),
    (r"py:.*", r"(float|int|bool|str|bytes|dict|list|tuple|object|callable|type|"
               r"Exception|ValueError|TypeError|RuntimeError|UserWarning|"
               r"NotImplementedError|OSError|BaseException)"),
]

# -- autodoc / numpydoc -------------------------------------------------------
autodoc_default_options = {
    "members": True,
    "member-order": "bysource",
    "show-inheritance": True,
}
autodoc_typehints = "none"          # the numpydoc sections carry the types
autodoc_class_signature = "mixed"
numpydoc_show_class_members = False  # autodoc lists the members itself
numpydoc_class_members_toctree = False
numpydoc_xref_param_type = False

# -- myst / myst-nb -----------------------------------------------------------
nb_execution_mode = "off"           # render the saved outputs, never execute
# no MathJax: the formulas are written in Unicode, as in the README and the docstrings, so the
# site needs no network to read (a "$...$" in a notebook is plain text, never math)
myst_heading_anchors = 3

# -- HTML ---------------------------------------------------------------------
html_theme = "alabaster"
html_title = f"pwlcomp {release}"
html_theme_options = {
    "description": "NN compensation of piecewise-linear actuators, on python-control",
    # alabaster moves the sidebar into a band across the top below page_width: 1000 px
    # keeps it beside the text on a 1024 px window; docs/_static/pwlcomp.css lets the page
    # grow with the window beyond that (up to 1340 px, for the notebooks' 90-column code)
    "page_width": "1000px",
    "body_max_width": "none",
    "sidebar_width": "230px",
    "fixed_sidebar": True,
}
html_static_path = ["_static"]
html_css_files = ["pwlcomp.css"]
html_sidebars = {"**": ["about.html", "navigation.html", "searchbox.html"]}
html_show_sourcelink = False
