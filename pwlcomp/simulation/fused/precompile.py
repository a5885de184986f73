"""Compile the fused backends into numba's on-disk cache where the package is built.

``pip install .`` builds the wheel on the machine it installs on, and
``setup.py``'s build step runs ``python -m pwlcomp.simulation.fused.precompile`` on the built
package. The cache files numba writes into the built package's
``__pycache__`` then ship in the wheel, so that the first simulation after the
install loads the compiled loops (about 0.15 s) instead of compiling them (10 to
20 s).

numba finds such a cache after the install moved the files: it keys each
cached function on its source file's *content* hash (numba/numba#10659; an
older numba stamps the file's modification time, which the install changes),
the numba version, the Python version and the CPU. Where any of these differ
(a wheel built on another machine, another numba) numba ignores the shipped
cache and compiles as it would without it; nothing else depends on it.

:data:`LOOPS` runs each loop once, on the paper's nn loop: the compiled entry
points and argument types every user path shares (``tests/simulation/test_precompile.py``
checks that every mode, reference, actuator kind, fault, sampled option and a
Monte Carlo draw compile nothing beyond them).
"""

from __future__ import annotations

import os
import subprocess
import sys
import time

__all__ = ["precompile", "LOOPS"]


def _continuous() -> None:
    from .continuous import warm_up  # noqa: PLC0415

    warm_up()


def _sampled() -> None:
    from .sampled import warm_up_sampled  # noqa: PLC0415

    warm_up_sampled()


#: the two compiled loops, by name: each function compiles (or loads) one by a short
#: run of the paper's nn loop
LOOPS = {"continuous": _continuous, "sampled": _sampled}


def precompile(progress=None) -> float:
    """Compile (or load) the continuous and the sampled fused loop, side by side.

    The sampled loop compiles in a second process while this one compiles the
    continuous loop (they share no compiled function).

    Parameters
    ----------
    progress : callable, optional
        Called with a line of text before and after.

    Returns
    -------
    float
        The wall-clock time (s) it took.

    Raises
    ------
    RuntimeError
        If the second process failed.
    """
    say = progress or (lambda _line: None)
    t0 = time.perf_counter()
    say("pwlcomp: compiling the fused loops (numba, once for this machine)")
    child = subprocess.Popen([sys.executable, "-m", "pwlcomp.simulation.fused.precompile",
                              "sampled"],
                             env=dict(os.environ))
    try:
        _continuous()
    finally:
        code = child.wait()
    if code != 0:
        raise RuntimeError(f"compiling the sampled loop failed (exit {code})")
    seconds = time.perf_counter() - t0
    say(f"pwlcomp: compiled in {seconds:.1f} s")
    return seconds


if __name__ == "__main__":  # pragma: no cover - run by setup.py's build step
    if len(sys.argv) > 1:
        LOOPS[sys.argv[1]]()
    else:
        precompile(lambda line: print(line, file=sys.stderr, flush=True))
