"""Beyond the paper: dead-zone, saturation and backlash actuators under the same compensator.

The paper's conclusion says the scheme "can be further applied to backlash,
hysteresis, and another actuator nonlinear compensation". :func:`study` puts each
of these actuators in the paper's loop (same plant, PI and compensator gains) and
measures, against the linear loop with an ideal actuator, the uncompensated
(``pwl``), fixed-inverse (``inverse``) and NN-compensated (``nn``) deviations.
For saturation, which no compensator can undo, it measures instead what the
anti-windup buys: the compensator command ``u`` with and without it.

The numbers are plain data; :func:`pwlcomp.reproduction.figures.beyond_figure`
draws them.
"""

from __future__ import annotations

import math
from dataclasses import replace
from typing import Any

import numpy as np

from ..errors import SimulationError
from ..nonlinearity import Backlash, DeadZone, Saturation
from ..params.paper import PaperConfig, as_config
from ..simulation.driver import simulate
from ..studies.measure import metrics, ratio
from .settings import MIN_DEVIATION

__all__ = ["CASES", "study", "runs"]

#: (label, reference, actuator) — the saturation limits are ones the loop actually
#: reaches: ``|T_des|`` peaks near 0.65 on the sine and near 1 on the square wave
CASES = (
    ("dead zone [-0.15, 0.2]", "sine", DeadZone(-0.15, 0.2)),
    ("dead zone [-0.15, 0.2]", "square", DeadZone(-0.15, 0.2)),
    ("backlash, width 0.1", "sine", Backlash(0.1)),
    ("backlash, width 0.1", "square", Backlash(0.1)),
    ("saturation ±0.5", "sine", Saturation(-0.5, 0.5)),
    ("saturation ±0.8", "square", Saturation(-0.8, 0.8)),
)


def _max_abs(resp, name):
    return float(np.max(np.abs(np.asarray(resp.outputs[name]))))


def _bounded(act) -> bool:
    """An actuator with a finite output range (its no-anti-windup run is made too)."""
    return math.isfinite(act.output_range[0]) or math.isfinite(act.output_range[1])


def runs(config: PaperConfig | None = None, references=("sine", "square")) -> list:
    """The ``(config, mode, reference)`` of every run :func:`study` makes, in its order.

    Parameters
    ----------
    config : PaperConfig, optional
        As for :func:`study`.
    references : sequence of str
        As for :func:`study`.

    Returns
    -------
    list of tuple
        For a caller that runs them ahead (on several cores) and hands
        :func:`study` a ``run`` that finds them.
    """
    cfg = as_config(config)
    out = []
    for _, ref, act in CASES:
        if ref not in references:
            continue
        c = replace(cfg, actuator=act)
        out += [(c, mode, ref) for mode in ("linear", "pwl", "inverse", "nn")]
        if _bounded(act):
            out.append((replace(c, compensator=replace(c.compensator, anti_windup=False)),
                        "nn", ref))
    return out


def study(config: PaperConfig | None = None, duration: float = 20.0, *,
          backend: str = "fused", run=None, references=("sine", "square")) -> dict:
    """Simulate every case of :data:`CASES` in every mode.

    Parameters
    ----------
    config : PaperConfig, optional
        The loop around the actuators (the paper's by default); its actuator
        is replaced case by case.
    duration : float
        Length of each run (s).
    backend : str
        Simulation backend.
    run : callable, optional
        ``run(config, mode, reference) -> TimeResponseData`` to use instead of
        :func:`pwlcomp.simulate` (the reproduce job passes its cached runner).
    references : sequence of str
        Only the cases with these references are run.

    Returns
    -------
    dict
        ``rows``: one dict per case with ``actuator``, ``kind``, ``reference``,
        ``rms_deviation`` per mode (``pwl``, ``inverse``, ``nn``), ``ratio_nn_pwl``
        (``None`` when PI alone deviates by less than
        :data:`~pwlcomp.reproduction.settings.MIN_DEVIATION`),
        ``max_abs_u_nn``, ``max_abs_T_nn``; bounded actuators (saturation) also have
        ``max_abs_u_no_anti_windup`` (``None`` with ``diverged_no_anti_windup``
        set when that run was stopped as divergent) and ``limits``.
        ``responses``: the runs, keyed ``(row index, mode)``, for
        :func:`~pwlcomp.reproduction.figures.beyond_figure`.

    Raises
    ------
    pwlcomp.SimulationError
        If a run fails (other than the saturation runs without anti-windup,
        which are recorded as divergent).
    """
    cfg = as_config(config)
    if run is None:
        def run(c, mode, ref):
            return simulate(c, mode, ref, duration, backend=backend)
    rows: list[dict] = []
    responses: dict = {}
    for label, ref, act in CASES:
        if ref not in references:
            continue
        c = replace(cfg, actuator=act)
        i = len(rows)  # responses are keyed by row index
        lin = run(c, "linear", ref)
        responses[i, "linear"] = lin
        row: dict[str, Any] = {"actuator": label, "kind": type(act).__name__,
                               "reference": ref, "rms_deviation": {}}
        for mode in ("pwl", "inverse", "nn"):
            r = run(c, mode, ref)
            responses[i, mode] = r
            row["rms_deviation"][mode] = metrics(r, lin)["rms_deviation"]
        nn = responses[i, "nn"]
        pwl_dev = row["rms_deviation"]["pwl"]  # nothing to compensate: no ratio (None)
        row["ratio_nn_pwl"] = (ratio(row["rms_deviation"]["nn"], pwl_dev)
                               if pwl_dev >= MIN_DEVIATION else None)
        row["max_abs_u_nn"] = _max_abs(nn, "u")
        row["max_abs_T_nn"] = _max_abs(nn, "T")
        if _bounded(act):
            no_aw = replace(c, compensator=replace(c.compensator, anti_windup=False))
            try:
                row["max_abs_u_no_anti_windup"] = _max_abs(run(no_aw, "nn", ref), "u")
                row["diverged_no_anti_windup"] = None
            except SimulationError as exc:  # stopped at the divergence limit
                row["max_abs_u_no_anti_windup"] = None
                row["diverged_no_anti_windup"] = str(exc)
            row["limits"] = list(act.output_range)
        rows.append(row)
    return {"rows": rows, "responses": responses}
