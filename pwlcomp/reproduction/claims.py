"""The paper's claims, each checked against the reproduction's runs.

A :class:`Claim` keeps together what the paper says, the criterion pwlcomp
reads it as, how the numbers are measured from the runs, the verdict, and the
sentence that reports the measurement: one claim, one place. :data:`CLAIMS`
lists the six claims of Section 5 and Theorem 2; :func:`check_claims` turns
them into the plain-data records of ``metrics.json``, and :func:`claim_text`
words a record for ``report.md``.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NamedTuple

from ..studies.measure import nothing_acted, ratio
from .settings import (
    EDGE_SKIP,
    KB_SHRINK,
    MIN_DEVIATION,
    MUCH_HIGHER,
    RATIO_TARGET,
    REFERENCES,
)

__all__ = ["Claim", "Evidence", "CLAIMS", "check_claims", "claim_text", "fmt",
           "unmeasurable"]


class Evidence(NamedTuple):
    """The runs a claim is judged on (rows of :func:`pwlcomp.reproduction.reproduce`).

    Parameters
    ----------
    by : dict
        ``(reference, mode) -> row`` of the main runs.
    kb_sweep : list of dict
        The K_b sweep rows.
    gain_scale : list of dict
        Per reference, the PI gain scale search.
    theorem2 : dict
        :func:`pwlcomp.analysis.theorem.theorem2` of the configuration.
    actuator : pwlcomp.Nonlinearity, optional
        The configured actuator: with an ideal one the reason a claim is not
        judged is that, not the runs' length.
    """

    by: dict            #: (reference, mode) -> row of the main runs
    kb_sweep: list      #: the K_b sweep rows
    gain_scale: list    #: per reference, the PI gain scale search
    theorem2: dict      #: pwlcomp.analysis.theorem.theorem2 of the configuration
    actuator: object = None  #: the configured actuator (why nothing deviated), if known


@dataclass(frozen=True)
class Claim:
    """One claim of the paper: its reading, its measurement, its verdict, its wording.

    Parameters
    ----------
    id : int
        Its number in the report.
    claim : str
        The claim, in pwlcomp's words.
    paper : str
        Where and how the paper states it.
    criterion : callable
        ``Evidence -> str``: what "holds" means, numbers included.
    measure : callable
        ``Evidence -> dict``: the measured numbers (plain data).
    holds : callable
        ``measured -> bool``.
    wording : callable
        ``measured -> str``: the measurement as a sentence for the report.
    needs : tuple of str
        The references whose uncompensated (PI alone) runs must deviate
        measurably from the linear loop for a verdict (:func:`unmeasurable`).
    """

    id: int
    claim: str
    paper: str
    criterion: Callable[[Evidence], str]
    measure: Callable[[Evidence], dict]
    holds: Callable[[dict], bool]
    wording: Callable[[dict], str]
    needs: tuple = REFERENCES

    def check(self, ev: Evidence) -> dict:
        """The record of ``metrics.json``: ``id, claim, paper, criterion, measured, holds,
        not_judged``.

        ``holds`` is ``None`` (and ``not_judged`` says why) when the run gives
        nothing to judge: PI alone does not deviate measurably from the linear
        loop for a reference the claim needs.

        Parameters
        ----------
        ev : Evidence
            The runs to judge the claim on.

        Returns
        -------
        dict
            ``measured`` is plain data; ``holds`` a bool.
        """
        measured = self.measure(ev)
        why = unmeasurable(ev.by, self.needs, ev.actuator)
        return {"id": self.id, "claim": self.claim, "paper": self.paper,
                "criterion": self.criterion(ev), "measured": measured,
                "holds": None if why else bool(self.holds(measured)), "not_judged": why}


def unmeasurable(by: dict, references=REFERENCES, actuator=None) -> str | None:
    """Why nothing can be judged on these references' runs, or ``None`` if it can.

    A verdict on compensation needs something to compensate: PI alone (mode
    ``pwl``) must deviate from the linear loop by at least :data:`MIN_DEVIATION`
    rms. Below that the nonlinearity has not acted (a run too short to leave the
    actuator's middle segment) and ratios to that deviation are noise.

    Parameters
    ----------
    by : dict
        ``(reference, mode) -> row`` of the main runs (``rms_deviation``).
    references : sequence of str
    actuator : pwlcomp.Nonlinearity, optional
        The configured actuator: an ideal one (every slope 1) is the reason,
        whatever the duration (:func:`pwlcomp.studies.measure.nothing_acted`).

    Returns
    -------
    str or None

    Examples
    --------
    >>> unmeasurable({("sine", "pwl"): {"rms_deviation": 0.0}}, ["sine"])[:54]
    'PI alone deviates from the linear loop by 0 rad/s rms '
    """
    low = [(ref, by[ref, "pwl"]["rms_deviation"]) for ref in references]
    low = [(ref, d) for ref, d in low if not d >= MIN_DEVIATION]  # nan is low too
    if not low:
        return None
    return ("PI alone deviates from the linear loop by " + ", ".join(
        f"{fmt(d, 2)} rad/s rms ({ref})" for ref, d in low) + f", below the "
        f"{MIN_DEVIATION:g} rad/s this reproduction can measure: "
        + nothing_acted(actuator))


def fmt(x, digits=4) -> str:
    """A number for a report: ``—`` for None, ``∞`` for inf, ``n/a`` for nan and -inf.

    Parameters
    ----------
    x : float or None
        The number.
    digits : int
        Significant digits.

    Returns
    -------
    str

    Examples
    --------
    >>> fmt(None), fmt(float("inf")), fmt(0.123456, 3)
    ('—', '∞', '0.123')
    """
    if x is None:
        return "—"
    if isinstance(x, float) and x != x:
        return "n/a"
    if isinstance(x, float) and abs(x) == float("inf"):
        return "∞" if x > 0 else "n/a"
    return f"{x:.{digits}g}"


# -- (1) the nonlinearity degrades tracking ------------------------------------
def _measure_1(ev):
    by = ev.by
    return {ref: {"rms_error_linear": by[ref, "linear"]["rms_error"],
                  "rms_error_pwl": by[ref, "pwl"]["rms_error"],
                  "ratio": ratio(by[ref, "pwl"]["rms_error"], by[ref, "linear"]["rms_error"])}
            for ref in REFERENCES}


def _words_1(m):
    return "; ".join(f"{ref}: rms error {fmt(v['rms_error_pwl'])} (pwl) vs "
                     f"{fmt(v['rms_error_linear'])} (linear), ratio {fmt(v['ratio'])}"
                     for ref, v in m.items()) + "."


_CLAIM_1 = Claim(
    1, "The piecewise-linear nonlinearity degrades the tracking performance",
    "Section 5, Fig. 6: the nonlinearity degrades the system performance",
    lambda ev: ("rms tracking error with the PWL actuator (PI only) > 1.01 x that of the "
                "linear loop, for both references"),
    _measure_1, lambda m: all(v["ratio"] > 1.01 for v in m.values()), _words_1)


# -- (2) NN compensation restores the linear loop --------------------------------
def _measure_2(ev):
    by = ev.by
    return {ref: {"rms_deviation_pwl": by[ref, "pwl"]["rms_deviation"],
                  "rms_deviation_nn": by[ref, "nn"]["rms_deviation"],
                  "ratio": ratio(by[ref, "nn"]["rms_deviation"],
                                 by[ref, "pwl"]["rms_deviation"])}
            for ref in REFERENCES}


def _words_2(m):
    return "; ".join(f"{ref}: rms deviation {fmt(v['rms_deviation_nn'], 3)} (nn) vs "
                     f"{fmt(v['rms_deviation_pwl'], 3)} (pwl), ratio {fmt(v['ratio'], 3)}"
                     for ref, v in m.items()) + "."


_CLAIM_2 = Claim(
    2, "NN compensation restores the linear loop's response",
    "Section 5, Fig. 7: applying the NN compensator greatly reduces the tracking error",
    lambda ev: (f"rms |w_nn - w_linear| <= {RATIO_TARGET:g} x rms |w_pwl - w_linear| over "
                "the whole run, for both references"),
    _measure_2, lambda m: all(v["ratio"] <= RATIO_TARGET for v in m.values()), _words_2)


# -- (3) T with compensation converges to T without the nonlinearity -------------
def _measure_3(ev):
    m = {}
    for ref in REFERENCES:
        nn, pwl, lin = ev.by[ref, "nn"], ev.by[ref, "pwl"], ev.by[ref, "linear"]
        m[ref] = {
            "rms_actuator_deviation_ss_nn": nn["rms_actuator_deviation_ss"],
            "rms_actuator_deviation_ss_pwl": pwl["rms_actuator_deviation_ss"],
            "ratio_ss": ratio(nn["rms_actuator_deviation_ss"],
                              pwl["rms_actuator_deviation_ss"]),
            "ratio_last_half_with_edges": ratio(nn["rms_actuator_deviation_last_half"],
                                                pwl["rms_actuator_deviation_last_half"]),
            "max_abs_T_linear": lin["max_abs_T"],
        }
    return m


def _words_3(m):
    s = "; ".join(
        f"{ref}: rms T deviation (_ss) {fmt(v['rms_actuator_deviation_ss_nn'], 3)} N·m (nn) "
        f"vs {fmt(v['rms_actuator_deviation_ss_pwl'], 3)} N·m (pwl), ratio "
        f"{fmt(v['ratio_ss'], 3)}; over the plain last half, reference jumps included, the "
        f"ratio is {fmt(v['ratio_last_half_with_edges'], 3)}" for ref, v in m.items())
    return (s + ". At a jump of the square wave the linear loop's T jumps with w_d in the "
            "same instant (T = T_des is algebraic in w_d), while the compensated "
            "actuator's T = P(u_hat) follows a state within milliseconds; one grid sample "
            "at each edge then carries a deviation of Kp·Δw_d, which the _ss window "
            "leaves out.")


_CLAIM_3 = Claim(
    3, "The control input T with NN compensation converges to T without the nonlinearity",
    "Section 5, Fig. 8: T(t) with NN compensation, except oscillation, converges to the "
    "control input without the nonlinearity",
    lambda ev: (f"over the last half of the run (without the {EDGE_SKIP:g} s after each "
                f"reference jump), rms |T_nn - T_linear| <= {RATIO_TARGET:g} x rms "
                "|T_pwl - T_linear|, for both references"),
    _measure_3, lambda m: all(v["ratio_ss"] <= RATIO_TARGET for v in m.values()), _words_3)


# -- (4) the Eq. (49) bound shrinks with K_b (and bounds what is measured) -------
def _full(ev):
    return [r for r in ev.kb_sweep if r["design"] == "full"]


def _measure_4(ev):
    full = _full(ev)
    bounds = [r["eq49_bound"] for r in full]
    meas = [r["max_T_tilde_ss"] for r in full]
    return {"Kb": [r["Kb"] for r in full], "eq49_bound": bounds, "max_T_tilde_ss": meas,
            "bound_over_measured_min": min(ratio(b, x) for b, x in
                                           zip(bounds, meas, strict=True)),
            "constants": ev.theorem2["constants"]}


def _holds_4(m):
    bounds, meas = m["eq49_bound"], m["max_T_tilde_ss"]
    return (all(b2 < b1 for b1, b2 in zip(bounds, bounds[1:], strict=False))
            and all(b >= x for b, x in zip(bounds, meas, strict=True)))


def _words_4(m):
    meas = ("K_b = " + ", ".join(f"{k:g}" for k in m["Kb"]) + ": bound "
            + ", ".join(fmt(b, 3) for b in m["eq49_bound"]) + " N·m; measured "
            + ", ".join(fmt(x, 3) for x in m["max_T_tilde_ss"]) + " N·m. ")
    below = [f"{k:g}" for k, b, x in zip(m["Kb"], m["eq49_bound"], m["max_T_tilde_ss"],
                                          strict=True) if b < x]
    if below:
        return meas + "The bound is *below* the measured value at K_b = " + ", ".join(below) + "."
    return meas + (f"The bound holds, at least {fmt(m['bound_over_measured_min'], 2)} times "
                   f"the measured value: with k = {m['constants']['k']:g} the term "
                   "k·a² = (Z_M k + C1)²/(4k) dominates it.")


_CLAIM_4 = Claim(
    4, "The bound on T~ shrinks as K_b grows",
    "Theorem 2, Eq. (49): |T~| <= (k a^2 + C0) / K_b",
    lambda ev: ("the Eq. (49) bound decreases along the K_b sweep and lies above the "
                "measured steady-state max |T~| at every K_b (full design, sine reference)"),
    _measure_4, _holds_4, _words_4, needs=("sine",))


# -- (5) T~ can be made small by increasing K_b: measured ---------------------
def _measure_5(ev):
    full = _full(ev)
    meas = [r["max_T_tilde_ss"] for r in full]
    no_v2 = [r for r in ev.kb_sweep if r["design"] == "without v2"]
    return {"Kb": [r["Kb"] for r in full], "max_T_tilde_ss": meas,
            "shrink_factor": ratio(meas[-1], meas[0]),
            "v2_in_design": bool(ev.theorem2["use_robust"]),
            "without_v2": {"Kb": [r["Kb"] for r in no_v2],
                           "max_T_tilde_ss": [r["max_T_tilde_ss"] for r in no_v2],
                           "shrink_factor": ratio(no_v2[-1]["max_T_tilde_ss"],
                                                  no_v2[0]["max_T_tilde_ss"])}}


def _criterion_5(ev):
    full = _full(ev)
    return (f"steady-state max |T~| at the largest K_b ({full[-1]['Kb']:g}) <= {KB_SHRINK:g} "
            f"x that at K_b = {full[0]['Kb']:g} (full design, sine reference)")


def _words_5(m):
    nv = m["without_v2"]
    full = (f"with the full design, raising K_b from {m['Kb'][0]:g} to {m['Kb'][-1]:g} "
            f"changes the steady max |T~| by a factor {fmt(m['shrink_factor'], 3)} ("
            + ", ".join(fmt(x, 3) for x in m["max_T_tilde_ss"]) + " N·m)")
    without = ("Without v2 the same sweep gives "
               + ", ".join(fmt(x, 3) for x in nv["max_T_tilde_ss"])
               + f" N·m (factor {fmt(nv['shrink_factor'], 3)})")
    acts = m["shrink_factor"] <= KB_SHRINK
    if not m.get("v2_in_design", True):
        return (full + ": this design has no v2 (use_robust = false), "
                + ("and K_b acts as the theorem says." if acts else
                   "and even so K_b does not shrink T~ by the criterion's factor."))
    if acts:
        return full + ": K_b acts as the theorem says. " + without + "."
    if nv["shrink_factor"] <= KB_SHRINK:
        return (full + ": the robustifying term v2, whose gain on T~ is about "
                "K_Z1(‖Ẑ‖+Z_M) plus the steep tanh(T~/δ) terms, already acts on T~ and "
                "K_b has little left to do. " + without + ": there K_b does act as the "
                "theorem says.")
    return full + ". " + without + ": K_b does not shrink T~ by the criterion's factor in "\
        "either design."


_CLAIM_5 = Claim(
    5, "T~ can be made arbitrarily small by increasing K_b (measured)",
    "Theorem 2: the error T~ can be arbitrarily made small by increasing the gain K_b",
    _criterion_5, _measure_5, lambda m: m["shrink_factor"] <= KB_SHRINK, _words_5,
    needs=("sine",))


# -- (6) PI without NN needs much higher gain for the same performance ------------
_SCALE_KEYS = ("scale", "scale_interval", "target_rms_error", "rms_error_at_1",
               "rms_error_at_scale", "reached", "range")


def _measure_6(ev):
    return {g["reference"]: {k: g[k] for k in _SCALE_KEYS} for g in ev.gain_scale}


def _words_6(m):
    parts = []
    for ref, v in m.items():
        if v["reached"]:
            lo, hi = v["scale_interval"]
            parts.append(f"{ref}: scale {fmt(v['scale'], 4)} (bracket [{fmt(lo, 4)}, "
                         f"{fmt(hi, 4)}]) brings the pwl loop's rms error from "
                         f"{fmt(v['rms_error_at_1'])} to {fmt(v['rms_error_at_scale'])} "
                         f"<= target {fmt(v['target_rms_error'])}")
        else:
            parts.append(f"{ref}: not reached within scales {v['range']} (rms error "
                         f"{fmt(v['rms_error_at_scale'])} at {v['range'][1]:g} > target "
                         f"{fmt(v['target_rms_error'])})")
    if not any(v["reached"] for v in m.values()):
        return "; ".join(parts) + "."
    return ("; ".join(parts) + ". A scaled loop is *faster* than the compensated one (the "
            "linear loop itself is slow: its slow pole is in the summary above); it matches "
            "the rms error, not the designed linear response.")


_CLAIM_6 = Claim(
    6, "PI without NN compensation requires much higher gain for the same performance",
    "Section 4 (after Eq. 50) and the abstract",
    lambda ev: ("same performance = the same rms tracking error |w_d - w| over the run as "
                "the NN-compensated loop with the nominal gains; 'much higher' = (Kp, Ki) "
                f"scaled by at least {MUCH_HIGHER:g}; holds if the scale needed is >= "
                f"{MUCH_HIGHER:g} (or not reachable) for both references"),
    _measure_6,
    lambda m: all((not v["reached"]) or v["scale"] >= MUCH_HIGHER for v in m.values()),
    _words_6)


#: the claims checked by :func:`pwlcomp.reproduction.reproduce`, in the report's order
CLAIMS = (_CLAIM_1, _CLAIM_2, _CLAIM_3, _CLAIM_4, _CLAIM_5, _CLAIM_6)


def check_claims(ev: Evidence) -> list[dict]:
    """Every claim of :data:`CLAIMS` checked: the records of ``metrics.json``.

    Parameters
    ----------
    ev : Evidence
        The runs to judge the claims on.

    Returns
    -------
    list of dict
        ``{"id", "claim", "paper", "criterion", "measured", "holds", "not_judged"}``
        each (``holds`` ``None`` when not judged).
    """
    return [c.check(ev) for c in CLAIMS]


def claim_text(record: dict) -> str:
    """The measurement of a claim record (from :func:`check_claims`) as a sentence.

    Parameters
    ----------
    record : dict
        One record of :func:`check_claims`.

    Returns
    -------
    str
        The ``wording`` of its :class:`Claim`, applied to ``measured``.
    """
    by_id = {c.id: c for c in CLAIMS}
    return by_id[record["id"]].wording(record["measured"])
