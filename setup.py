"""The build step that ships numba's compiled loops in the wheel (the rest is pyproject.toml).

After the usual ``build_py``, ``python -m pwlcomp.simulation.fused.precompile`` runs on the built
package, so that numba's cache lands in its ``__pycache__`` and the first run
after ``pip install .`` does not compile (see ``pwlcomp/simulation/fused/precompile.py``). It
costs the build the compilation (10 to 20 s) and the build environment the
runtime dependencies (``[build-system] requires``). Set
``PWLCOMP_PRECOMPILE=0`` (or false, no, off) to build a wheel without it (for another machine,
where the cache would not be used). A failed compilation only warns: the
package works without the cache, it compiles on first use instead.
"""

import os
import subprocess
import sys
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

#: the numba cache files a built package may hold
CACHE_GLOBS = ("*.nbi", "*.nbc")
#: the values of PWLCOMP_PRECOMPILE that turn the compilation off
OFF = {"0", "false", "no", "off"}


def _remove_cache(package: Path) -> None:
    for pattern in CACHE_GLOBS:
        for path in package.rglob(pattern):
            path.unlink()


class BuildPyCompiled(build_py):
    """build_py, then numba's cache of the fused loops compiled into the built package."""

    def run(self):
        super().run()
        off = os.environ.get("PWLCOMP_PRECOMPILE", "1").strip().lower() in OFF
        if getattr(self, "editable_mode", False) or off:
            return
        package = Path(self.build_lib) / "pwlcomp"
        _remove_cache(package)               # nothing stale from an earlier build
        env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
        # the built package first; pip's isolated build environment reaches its own
        # packages through PYTHONPATH too, so that is kept
        env["PYTHONPATH"] = os.pathsep.join(p for p in (self.build_lib, env.get("PYTHONPATH"))
                                            if p)
        env["PYTHONDONTWRITEBYTECODE"] = "1"   # the wheel ships the cache, not .pyc files
        env["MPLBACKEND"] = "Agg"
        done = subprocess.run([sys.executable, "-m", "pwlcomp.simulation.fused.precompile"], env=env,
                              cwd=self.build_lib, check=False)
        if done.returncode != 0:
            self.warn("pwlcomp: the fused loops were not compiled at build time "
                      f"(exit {done.returncode}); they compile on first use instead")
            _remove_cache(package)           # no half-written cache in the wheel


setup(cmdclass={"build_py": BuildPyCompiled})
