"""The digital controller as a Functional Mock-up Unit: :func:`export_fmu`.

A Co-Simulation FMU (FMI 2.0 or 3.0) around the exported C step
(:func:`pwlcomp.export.c_source`), for Simulink, OpenModelica, Dymola, Silver
or FMPy:

- inputs ``w_d`` (the reference), ``w`` (the measured velocity) and ``T`` (the
  actuator output held over the previous interval, ``T(t_k⁻)``), quantised
  inside by the configuration's ``w_quantum``/``T_quantum``; output ``u``;
  ``Ts`` a constant, the fixed communication step
  (``canHandleVariableCommunicationStepSize="false"``, FMI 3
  ``fixedInternalStepSize``, the default experiment's step size);
- ``doStep(t_k, Ts)`` runs one controller step on the inputs set at ``t_k``,
  after which the output is ``u_k``: held by the importer over the next
  interval, that is the sampled loop's one sample of delay (``delay = d > 1``:
  the FMU holds the ``d - 1`` newest commands and outputs the oldest; ``d = 0``
  cannot be an FMU's output after its step, and is refused);
- a communication step other than ``Ts`` is an error, and so is instantiating
  with a GUID (FMI 3: an instantiation token) other than this FMU's, which is
  a hash of its C source;
- ``sources/`` holds the C (and, for FMI 3, ``buildDescription.xml``), so that
  ``fmpy compile`` rebuilds the binary on another platform; the binary for
  this platform is built with the system ``cc`` against the FMI headers that
  FMPy ships (``pip install "pwlcomp[fmu]"``).

Each instance has its own state: two instances in one process are independent.
"""

from __future__ import annotations

import errno
import hashlib
import io
import os
import platform
import tempfile
import uuid
import zipfile
from pathlib import Path
from xml.sax.saxutils import escape

from .. import _validate as _v
from .._io import atomic_write_bytes
from ..params.paper import sampling_of
from .c import HEADER, SOURCE, c_source, check_export, out_folder, warn_if_unstable
from .c_kernels import literal
from .fmi_c import VR, wrapper_source
from .host import STRICT_FLAGS, run_compiler

__all__ = ["export_fmu", "fmu_files", "fmi_headers", "FMI_VERSIONS", "MODEL_IDENTIFIER",
           "WRAPPER"]

#: the FMI versions :func:`export_fmu` writes
FMI_VERSIONS = (2, 3)
#: the shared library's name in the FMU (``binaries/<platform>/pwlcomp_controller.so``)
MODEL_IDENTIFIER = "pwlcomp_controller"
#: the FMI interface's source file (beside the controller's in ``sources/``)
WRAPPER = "pwlcomp_fmu.c"


def fmi_headers() -> Path:
    """The folder of the FMI 2/3 C headers that FMPy ships.

    Returns
    -------
    pathlib.Path

    Raises
    ------
    RuntimeError
        If FMPy is not installed.
    """
    try:
        import fmpy  # noqa: PLC0415 - optional (the fmu extra)
    except ImportError:
        raise RuntimeError("export_fmu builds the FMU's binary against the FMI headers that "
                           "FMPy ships: pip install \"pwlcomp[fmu]\" (or binary=False for a "
                           "source-only FMU)") from None
    return Path(fmpy.__file__).parent / "c-code"


def _platform(fmi: int) -> str:
    """This machine's binaries folder: FMI 2 ``linux64``, FMI 3 ``x86_64-linux``."""
    system = {"Linux": "linux", "Darwin": "darwin", "Windows": "win"}.get(platform.system(),
                                                                         platform.system())
    machine = platform.machine().lower().replace("amd64", "x86_64").replace("arm64", "aarch64")
    if fmi == 2:
        return f"{system}{64 if machine in ('x86_64', 'aarch64') else 32}"
    return f"{machine}-{'windows' if system == 'win' else system}"


def _variables(fmi: int, Ts: str, description: str) -> str:
    """The ``ModelVariables`` element."""
    io_vars = [("w_d", "input", "the reference at t_k"),
               ("w", "input", "the measured velocity at t_k (quantised inside)"),
               ("T", "input", "the actuator output held over the previous interval, T(t_k-) "
                              "(quantised inside)")]
    if fmi == 2:
        rows = [f'    <ScalarVariable name="{n}" valueReference="{VR[n]}" causality="{c}" '
                f'variability="continuous" description="{d}">\n      <Real start="0"/>\n'
                "    </ScalarVariable>" for n, c, d in io_vars]
        rows += [f'    <ScalarVariable name="u" valueReference="{VR["u"]}" causality="output" '
                 f'variability="discrete" initial="exact" description="{description}">\n'
                 '      <Real start="0"/>\n    </ScalarVariable>',
                 f'    <ScalarVariable name="Ts" valueReference="{VR["Ts"]}" causality="local" '
                 'variability="constant" initial="exact" description="the sample time (s), '
                 f'the fixed communication step">\n      <Real start="{Ts}"/>\n'
                 "    </ScalarVariable>"]
    else:
        rows = [f'    <Float64 name="time" valueReference="{VR["time"]}" causality="independent" '
                'variability="continuous" description="simulation time"/>']
        rows += [f'    <Float64 name="{n}" valueReference="{VR[n]}" causality="{c}" '
                 f'description="{d}" start="0"/>' for n, c, d in io_vars]
        rows += [f'    <Float64 name="u" valueReference="{VR["u"]}" causality="output" '
                 f'variability="discrete" initial="exact" description="{description}" '
                 'start="0"/>',
                 f'    <Float64 name="Ts" valueReference="{VR["Ts"]}" causality="local" '
                 'variability="constant" description="the sample time (s), the fixed '
                 f'communication step" start="{Ts}"/>']
    return "  <ModelVariables>\n" + "\n".join(rows) + "\n  </ModelVariables>\n"


_QUOTE = {'"': "&quot;"}


def _model_description(fmi: int, token: str, Ts: float, summary: str, delay: int) -> str:
    from .._version import __version__  # noqa: PLC0415

    ts = repr(float(Ts))  # the shortest decimal that reads back as Ts exactly
    out_doc = escape(f"the command u_(k - {delay - 1}) after doStep(t_k): u_k held over the next "
                     "interval is the sampled loop's delay" if delay > 1 else
                     "the command u_k after doStep(t_k), held by the importer over the next "
                     "interval: the sampled loop's one sample of delay")
    head = (f'<?xml version="1.0" encoding="UTF-8"?>\n<fmiModelDescription fmiVersion="{fmi}.0" '
            f'modelName="{MODEL_IDENTIFIER}" '
            + (f'guid="{token}" ' if fmi == 2 else f'instantiationToken="{token}" ')
            + f'description="{escape(summary, _QUOTE)}" generationTool="pwlcomp {__version__}" '
            'variableNamingConvention="flat"' + (' numberOfEventIndicators="0"' if fmi == 2
                                                 else "") + ">\n")
    if fmi == 2:
        cs = (f'  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" '
              'canHandleVariableCommunicationStepSize="false" '
              'canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUstate="false" '
              'canSerializeFMUstate="false" providesDirectionalDerivative="false">\n'
              f'    <SourceFiles>\n      <File name="{WRAPPER}"/>\n      <File name="{SOURCE}"/>'
              "\n    </SourceFiles>\n  </CoSimulation>\n")
        structure = (f'  <ModelStructure>\n    <Outputs>\n      <Unknown index="{VR["u"]}" '
                     'dependencies=""/>\n    </Outputs>\n  </ModelStructure>\n')
    else:
        cs = (f'  <CoSimulation modelIdentifier="{MODEL_IDENTIFIER}" '
              'canHandleVariableCommunicationStepSize="false" '
              f'fixedInternalStepSize="{ts}" canGetAndSetFMUState="false" '
              'canSerializeFMUState="false" providesDirectionalDerivative="false" '
              'hasEventMode="false" providesIntermediateUpdate="false"/>\n')
        structure = (f'  <ModelStructure>\n    <Output valueReference="{VR["u"]}" '
                     'dependencies=""/>\n  </ModelStructure>\n')
    return (head + cs + f'  <DefaultExperiment startTime="0" stepSize="{ts}"/>\n'
            + _variables(fmi, ts, out_doc) + structure + "</fmiModelDescription>\n")


_BUILD_DESCRIPTION = f"""<?xml version="1.0" encoding="UTF-8"?>
<fmiBuildDescription fmiVersion="3.0">
  <BuildConfiguration modelIdentifier="{MODEL_IDENTIFIER}">
    <SourceFileSet language="C99">
      <SourceFile name="{WRAPPER}"/>
      <SourceFile name="{SOURCE}"/>
    </SourceFileSet>
  </BuildConfiguration>
</fmiBuildDescription>
"""


def fmu_files(config, *, fmi: int = 2, mode: str = "nn",
              precision: str = "double") -> dict[str, bytes]:
    """The FMU's files (no binary): its path inside the archive -> content.

    Parameters
    ----------
    config : PaperConfig
        With ``sampling`` set, ``delay >= 1``.
    fmi : {2, 3}
        The FMI version.
    mode : str
        The controller (:func:`pwlcomp.export.c_source`).
    precision : {'double', 'float32'}
        The controller's floating type (the FMU's variables are Float64).

    Returns
    -------
    dict
        ``modelDescription.xml`` and ``sources/...``.

    Raises
    ------
    ValueError
        For an unknown ``fmi``, ``mode`` or ``precision``, a configuration
        without ``sampling``, or ``sampling.delay == 0``.

    Examples
    --------
    >>> from pwlcomp import design_for_sampling
    >>> for name in fmu_files(design_for_sampling(None, 1e-3), fmi=3):
    ...     print(name)
    modelDescription.xml
    sources/buildDescription.xml
    sources/pwlcomp_controller.c
    sources/pwlcomp_controller.h
    sources/pwlcomp_fmu.c
    """
    if isinstance(fmi, bool) or fmi not in FMI_VERSIONS:
        raise ValueError(f"fmi must be 2 or 3 (the FMI version), got {fmi!r}")
    cfg = check_export(config, mode, precision)
    s = sampling_of(cfg)
    if s.delay < 1:
        raise ValueError("sampling.delay must be >= 1 for an FMU: its output is the command "
                         "after its step, applied over the next interval (one sample of delay "
                         f"at least), got delay = {s.delay}")
    header, source = c_source(cfg, mode, precision=precision)
    digest = hashlib.sha256(f"FMI {fmi}\n{header}{source}".encode()).digest()
    token = "{" + str(uuid.UUID(bytes=digest[:16], version=5)) + "}"
    wrapper = wrapper_source(fmi, token=token, Ts=literal(s.Ts), delay=s.delay,
                             w_quantum=literal(s.w_quantum), T_quantum=literal(s.T_quantum))
    lean = " (lean: use_nn off)" if mode == "nn" and not cfg.compensator.use_nn else ""
    summary = (f"pwlcomp digital controller: mode {mode!r}{lean}, {precision}, Ts = {s.Ts:g} s, "
               f"method {s.method!r}, delay {s.delay} (the output after doStep(t_k) is "
               f"u_(k-{s.delay - 1}))")
    files = {"modelDescription.xml": _model_description(fmi, token, s.Ts, summary, s.delay),
             f"sources/{HEADER}": header, f"sources/{SOURCE}": source,
             f"sources/{WRAPPER}": wrapper}
    if fmi == 3:
        files["sources/buildDescription.xml"] = _BUILD_DESCRIPTION
    return {name: text.encode() for name, text in sorted(files.items())}


def _binary(files: dict[str, bytes], fmi: int, cc: str) -> tuple[str, bytes]:
    """``binaries/<platform>/pwlcomp_controller.so`` built from ``files`` with ``cc``."""
    headers = fmi_headers()
    suffix = {"Darwin": ".dylib", "Windows": ".dll"}.get(platform.system(), ".so")
    with tempfile.TemporaryDirectory(prefix="pwlcomp-fmu-") as tmp:
        src = Path(tmp)
        for name, data in files.items():
            if name.startswith("sources/"):
                (src / name[len("sources/"):]).write_bytes(data)
        lib = src / (MODEL_IDENTIFIER + suffix)
        run_compiler([cc, *STRICT_FLAGS, "-shared", "-fPIC", "-fvisibility=hidden",
                      f"-I{headers}", f"-I{src}", "-o", str(lib), str(src / WRAPPER),
                      str(src / SOURCE), "-lm"], "the FMU's sources")
        return f"binaries/{_platform(fmi)}/{lib.name}", lib.read_bytes()


def export_fmu(config, path, *, fmi: int = 2, mode: str = "nn", precision: str = "double",
               binary: bool = True, cc: str = "cc") -> Path:
    """Write the controller as a Co-Simulation FMU (FMI 2.0 or 3.0) to ``path``.

    See the module docstring for its interface. An
    :class:`~pwlcomp.errors.UnstableSettingsWarning` says when the settings
    are ones the package knows to be unstable (the file is written all the
    same).

    Parameters
    ----------
    config : PaperConfig
        With ``sampling`` set, ``delay >= 1``.
    path : str or os.PathLike
        The ``.fmu`` file (its folder is created if needed); written whole or
        not at all.
    fmi : {2, 3}
        The FMI version.
    mode : str
        The controller (:func:`pwlcomp.export.c_source`).
    precision : {'double', 'float32'}
        The controller's floating type.
    binary : bool
        Build the binary for this platform (needs FMPy's FMI headers and
        ``cc``); ``False`` writes a source-only FMU (``fmpy compile`` builds it).
    cc : str
        The C compiler.

    Returns
    -------
    pathlib.Path
        ``path``.

    Raises
    ------
    ValueError
        For a bad argument (:func:`fmu_files`), or a ``path`` without the
        ``.fmu`` suffix.
    TypeError
        If ``path`` is not a path.
    OSError
        If ``path`` is a directory, or cannot be written.
    RuntimeError
        If the binary cannot be built (no FMPy, no compiler, a compiler
        message).

    Examples
    --------
    >>> import tempfile, zipfile
    >>> from pwlcomp import design_for_sampling
    >>> fmu = export_fmu(design_for_sampling(None, 1e-3), tempfile.mkdtemp() + "/c.fmu",
    ...                  binary=False)
    >>> "modelDescription.xml" in zipfile.ZipFile(fmu).namelist()
    True
    """
    files = fmu_files(config, fmi=fmi, mode=mode, precision=precision)
    warn_if_unstable(config, mode)
    _v.boolean("binary", binary)
    if isinstance(path, bool) or not isinstance(path, (str, os.PathLike)):
        raise TypeError(f"path must be a file path (str or os.PathLike), got {path!r}")
    target = Path(path)
    if target.is_dir():
        raise IsADirectoryError(errno.EISDIR, "path is a directory, not a .fmu file (it is left "
                                "as it is)", str(target))
    if target.suffix != ".fmu":
        raise ValueError(f"path must name a .fmu file, got {os.fspath(path)!r}")
    if target.exists() and not target.is_file():
        raise FileExistsError(errno.EEXIST, "path is not a regular file (it is left as it is)",
                              str(target))
    out_folder(target.parent, (), what="path's folder")
    if binary:
        name, data = _binary(files, fmi, cc)
        files[name] = data
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, data in files.items():
            zf.writestr(zipfile.ZipInfo(name, date_time=(2020, 1, 1, 0, 0, 0)), data,
                        compress_type=zipfile.ZIP_DEFLATED)
    return atomic_write_bytes(target, buf.getvalue())
