"""The exported controller on this machine: compile it, load it, drive the plant with it.

For the tests, the benchmarks and tutorial 04: :func:`compile_c` builds an
exported ``pwlcomp_controller.c`` into a shared library with the system C
compiler, :class:`CController` loads it with ``ctypes``, and :func:`drive`
runs the simulated sampled plant under any controller step.
"""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

import numpy as np

from .. import _validate as _v
from ..params.paper import as_config, sampling_of
from .c import PRECISIONS

__all__ = ["compile_c", "run_compiler", "CController", "drive", "CFLAGS", "STRICT_FLAGS"]

#: the warnings the exported C is promised to compile cleanly with, in both precisions
#: (``-Wdouble-promotion -Wfloat-conversion``: the float32 build computes in float only)
STRICT_FLAGS = ("-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-Wdouble-promotion",
                "-Wfloat-conversion", "-O2")
#: :func:`compile_c`'s flags: :data:`STRICT_FLAGS` for a shared library
CFLAGS = (*STRICT_FLAGS, "-shared", "-fPIC")


def run_compiler(command, what) -> None:
    """Run a compiler command; anything on stderr (a warning) is a failure.

    Parameters
    ----------
    command : sequence of str
        The command, the compiler first.
    what : str or os.PathLike
        What is compiled, for the message.

    Raises
    ------
    RuntimeError
        If the compiler is missing, fails or reports anything.
    """
    cc = str(command[0])
    if shutil.which(cc) is None:
        raise RuntimeError(f"no C compiler {cc!r} on PATH")
    run = subprocess.run([str(c) for c in command], capture_output=True, text=True, check=False)
    if run.returncode != 0 or run.stderr.strip():
        raise RuntimeError(f"{cc} failed on {what}: {run.stderr.strip()}")


def compile_c(source, library=None, *, cc: str = "cc") -> Path:
    """Compile an exported ``pwlcomp_controller.c`` into a shared library.

    Parameters
    ----------
    source : str or os.PathLike
        The ``.c`` file (its header beside it).
    library : str or os.PathLike, optional
        The library to write (default: ``libpwlcomp_controller.so`` beside it).
    cc : str
        The C compiler (:data:`CFLAGS` are passed, then ``-lm``).

    Returns
    -------
    pathlib.Path
        The library.

    Raises
    ------
    RuntimeError
        If the compiler is missing or reports anything (warnings are errors).
    """
    source = Path(source)
    library = source.with_name("libpwlcomp_controller.so") if library is None else Path(library)
    run_compiler([cc, *CFLAGS, "-o", str(library), str(source), "-lm"], source)
    return library


class CController:
    """An exported controller loaded with ``ctypes``: ``reset()``, ``step(w_d, w, T)``.

    Parameters
    ----------
    library : str or os.PathLike
        A shared library from :func:`compile_c`.
    precision : {'double', 'float32'}
        The precision it was exported in (its ``pwlcomp_real``).

    Attributes
    ----------
    size : int
        Bytes of the C state (``pwlcomp_state_size()``): the controller state
        ``[xi, (z), (compensator)]`` first, then its work space. Read and
        write the controller state through :meth:`states`.
    """

    def __init__(self, library, precision: str = "double"):
        import ctypes  # noqa: PLC0415

        _v.choice("precision", precision, PRECISIONS)
        real = ctypes.c_float if precision == "float32" else ctypes.c_double
        self.dtype = np.dtype(np.float32 if precision == "float32" else np.float64)
        self._lib = ctypes.CDLL(str(Path(library).resolve()))  # a bare name is not searched
        self._lib.pwlcomp_state_size.restype = ctypes.c_size_t
        self._lib.pwlcomp_init.argtypes = [ctypes.c_void_p]
        self._lib.pwlcomp_step.argtypes = [ctypes.c_void_p, real, real, real]
        self._lib.pwlcomp_step.restype = real
        self.size = int(self._lib.pwlcomp_state_size())
        self._buf = ctypes.create_string_buffer(self.size)
        self._ptr = ctypes.addressof(self._buf)
        self.reset()

    def reset(self) -> None:
        """``pwlcomp_init``: the configuration's initial state."""
        self._lib.pwlcomp_init(self._ptr)

    def states(self, n: int) -> np.ndarray:
        """The first ``n`` numbers of the state, as a writable numpy view.

        Parameters
        ----------
        n : int
            How many: the controller state's length
            (``len(controller_arrays(config, mode)[4])``) for the state
            itself, at most ``size`` over the item size.

        Returns
        -------
        numpy.ndarray
            A view (float64, or float32 for a float32 build) of the C state's
            buffer, no copy: writing into it sets the state :meth:`step`
            starts from.
        """
        return np.frombuffer(memoryview(self._buf), dtype=self.dtype, count=n)

    def step(self, w_d: float, w: float, T: float) -> float:
        """``pwlcomp_step``: one sample -> ``u_k``.

        The state advances by one sample; the caller quantises ``w`` and ``T``
        and applies the computation delay (as :func:`drive` does).

        Parameters
        ----------
        w_d : float
            The reference at this sample.
        w : float
            The measured velocity.
        T : float
            The measured actuator output, held over the previous interval
            (read by the compensators that measure it).

        Returns
        -------
        float
            The command ``u_k`` (a float32 build's, widened exactly).
        """
        return self._lib.pwlcomp_step(self._ptr, w_d, w, T)


def drive(config, step, reference="sine", duration: float = 20.0, *, mode: str = "nn"):
    """Run the sampled plant of ``config`` under an external controller ``step``.

    The plant side of :func:`pwlcomp.simulate` for a sampled loop (the same
    kernels: ZOH plant step, the held actuator, quantised measurements, the
    computation delay), in plain Python, with the controller replaced by
    ``step(w_d, w_m, T_m) -> u_k`` (e.g. :meth:`CController.step`). No
    disturbance, noise or actuator change.

    Parameters
    ----------
    config : PaperConfig
        With ``sampling`` set.
    step : callable
        The controller.
    reference : str or Reference
        The reference, read at the sample instants.
    duration : float
        A whole number of samples (s).
    mode : str
        The loop's actuator: the ideal one for ``'linear'``, else the
        configured one.

    Returns
    -------
    dict
        ``t``, ``w``, ``u`` and ``T`` at the sample instants (arrays).
    """
    from ..blocks.servo import (  # noqa: PLC0415
        _friction_args,  # noqa: PLC0415
        plant_step,
        plant_substeps,
    )
    from ..loops.discrete import quantize  # noqa: PLC0415
    from ..nonlinearity import IDEAL  # noqa: PLC0415
    from ..nonlinearity.kernels import actuator_output, actuator_sample  # noqa: PLC0415
    from ..signals.references import make_reference  # noqa: PLC0415
    from ..simulation.grid import sample_grid  # noqa: PLC0415

    cfg = as_config(config)
    s = sampling_of(cfg)
    t = sample_grid(_v.real("duration", duration, positive=True), s.Ts)
    ref = make_reference(reference)
    nl = IDEAL if mode == "linear" else cfg.actuator
    k = nl.kernel()
    m = float(nl.initial_state()[0]) if nl.nstates else 0.0
    p = cfg.plant
    fc, fv, vs = _friction_args(p)
    n_sub = plant_substeps(s.Ts, p.M, p.B, fc, fv, vs)
    w, T_held = 0.0, float(actuator_output(k.kind, m, 0.0, k.knots, k.values, k.slopes,
                                           k.params))
    buf = [0.0] * s.delay
    out = {name: np.empty(len(t)) for name in ("w", "u", "T")}
    for i, tk in enumerate(t):
        u = step(ref(tk)[0], quantize(w, s.w_quantum), quantize(T_held, s.T_quantum))
        buf.append(u)
        u_app = buf.pop(0)
        T, m = actuator_sample(k.kind, m, u_app, k.knots, k.values, k.slopes, k.params, s.Ts)
        out["w"][i], out["u"][i], out["T"][i] = w, u, T
        w = plant_step(w, T, 0.0, p.M, p.B, fc, fv, vs, s.Ts, n_sub)
        T_held = T
    out["t"] = t
    return out
