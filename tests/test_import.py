"""Importing pwlcomp is cheap, and a bad MPLBACKEND does not matter to it.

Each case runs in a fresh interpreter (``sys.modules`` of this one is full).
python-control imports matplotlib.pyplot and scipy.signal when it is imported
(about 1 s); the lazy package (PEP 562) and the command line's lazy choices
keep both out until a loop is built.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

import pwlcomp

ROOT = Path(__file__).resolve().parents[1]
HEAVY = ("control", "matplotlib.pyplot", "scipy.signal")


def _python(code, **env):
    environ = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"}
    environ.update(PYTHONPATH=str(ROOT), **env)
    return subprocess.run([sys.executable, "-c", code], cwd=ROOT, env=environ,
                          capture_output=True, text=True, timeout=60)


def _loaded(code, **env):
    """The HEAVY modules loaded after running ``code`` in a fresh interpreter."""
    proc = _python(code + f"\nimport sys; print([m for m in {HEAVY!r} if m in sys.modules])",
                   **env)
    assert proc.returncode == 0, proc.stderr
    return proc.stdout.strip().splitlines()[-1]


@pytest.mark.parametrize("code", [
    "import pwlcomp",
    "import pwlcomp; pwlcomp.PaperConfig(); pwlcomp.Sine(); pwlcomp.PwlcompWarning",
    "from pwlcomp import PaperConfig, load_config, PiecewiseLinear",
    "import pwlcomp; dir(pwlcomp)",
    "from pwlcomp.cli import main\ntry:\n    main(['--help'])\nexcept SystemExit:\n    pass",
])
def test_import_leaves_control_and_pyplot_out(code):
    assert _loaded(code) == "[]"


def test_a_loop_imports_control():
    """The check above would pass if it could not see an import."""
    assert _loaded("import pwlcomp; pwlcomp.closed_loop") == str(list(HEAVY))


def test_the_package_face_is_each_layers_all():
    """pwlcomp reads each layer's ``__all__`` from its source (without importing it): that
    reading must be the layer's own ``__all__``, in order, for every layer."""
    import importlib

    for face in pwlcomp.FACES:
        layer = importlib.import_module(f"pwlcomp.{face}")
        assert [n for n, f in pwlcomp._EXPORTS.items() if f == face] == list(layer.__all__)


def test_the_lazy_package_has_the_whole_api():
    assert pwlcomp.__all__ == list(pwlcomp._EXPORTS)
    assert set(pwlcomp.__all__) <= set(dir(pwlcomp))
    for name in pwlcomp.__all__:
        module = pwlcomp._EXPORTS[name]
        assert getattr(pwlcomp, name) is getattr(sys.modules[f"pwlcomp.{module}"], name)
    namespace = {}
    exec("from pwlcomp import *", namespace)  # noqa: S102 - __all__ through __getattr__
    assert set(pwlcomp.__all__) <= set(namespace)
    assert pwlcomp.simulation is sys.modules["pwlcomp.simulation"]  # a subpackage on access
    with pytest.raises(AttributeError, match="module 'pwlcomp' has no attribute 'simulat'"):
        pwlcomp.simulat  # noqa: B018


def test_help_with_a_bad_mplbackend():
    proc = subprocess.run([sys.executable, "-m", "pwlcomp", "--help"], cwd=ROOT,
                          env={**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "nonsense"},
                          capture_output=True, text=True, timeout=30)
    assert proc.returncode == 0 and proc.stderr == ""
    assert proc.stdout.startswith("usage: pwlcomp")


def test_a_command_with_a_bad_mplbackend_warns_in_one_line(tmp_path):
    png = tmp_path / "w.png"
    proc = subprocess.run(
        [sys.executable, "-m", "pwlcomp", "simulate", "--mode", "pwl", "--duration", "0.2",
         "--json", "--plot", str(png)], cwd=ROOT, capture_output=True, text=True, timeout=60,
        env={**os.environ, "PYTHONPATH": str(ROOT), "MPLBACKEND": "nonsense"})
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr.splitlines() == [
        "pwlcomp simulate: warning: MPLBACKEND='nonsense' is not a matplotlib backend; "
        "ignored (pwlcomp draws on matplotlib's Agg canvas, whatever the backend)"]
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_library_with_a_bad_mplbackend():
    code = ("import os, warnings\nwarnings.simplefilter('error')\nimport pwlcomp\n"
            "try:\n    pwlcomp.simulate\nexcept pwlcomp.PwlcompWarning as w:\n    print(w)\n"
            "r = pwlcomp.simulate(mode='pwl', duration=0.2)\n"
            "print(os.environ['MPLBACKEND'], r.outputs['w'].shape)")
    proc = _python(code, MPLBACKEND="nonsense")
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.splitlines() == [
        "MPLBACKEND='nonsense' is not a matplotlib backend; ignored (pwlcomp draws on "
        "matplotlib's Agg canvas, whatever the backend)",
        "nonsense (21,)"]  # the variable is left as it was, for other programs
