"""The catalogue of bad inputs, API and command line: each one a clear error.

This file fills the gaps left by the bad-input tables of test_params,
test_nonlinearity, test_simulate, test_config, test_cli, test_faults and
test_sweep (none is repeated here). The rule for every row: a ``TypeError``
or ``ValueError`` (a ``ConfigError`` is a ``ValueError``) whose message names
the parameter and repeats the value; on the command line a non-zero exit and
one line on stderr that names the argument (or the file and the key), no
traceback.

Callables inside a run are in test_reliability.py: a failure *during* the
integration is a ``SimulationError`` (mode, time, cause), not bad input.
"""

from __future__ import annotations

import dataclasses
import math
import os
import subprocess
import sys
import threading
import time
import warnings

import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.cli import main
from pwlcomp.nonlinearity import Backlash, DeadZone, Saturation
from pwlcomp.params.compensators import MAX_HIDDEN
from pwlcomp.params.toml import ConfigError, load_config, loads_config
from pwlcomp.signals.faults import ActuatorChange, MeasurementNoise, StepDisturbance
from pwlcomp.signals.references import FunctionReference, Reference, Sine, Square
from pwlcomp.simulation.driver import MAX_BREAKS, SIGNAL_LIMIT
from pwlcomp.simulation.grid import MAX_SAMPLES, time_grid

PAPER = pc.PiecewiseLinear.from_paper()
NAN, INF = math.nan, math.inf


class _NaNReference(Reference):
    """A user's Reference subclass (Python-evaluated) that returns garbage."""

    def __call__(self, t):
        return NAN, 0.0


class _ScalarReference(Reference):
    def __call__(self, t):
        return 1.0  # should be (w_d, dw_d)


def _boom(t):
    return 1.0 / 0.0


def _sim(**kwargs):
    args = {"mode": "pwl", "reference": "sine", "duration": 0.5}
    args.update(kwargs)
    return pc.simulate(**args)


# (factory, exception, message) -- the message always names the parameter
API = {
    # --- PlantParams / Friction (test_params covers M, B signs, nan, str) --
    "Friction.viscous nan": (lambda: pc.Friction(viscous=NAN), ValueError,
                             r"Friction\.viscous must be finite, got nan"),
    "Friction.viscous str": (lambda: pc.Friction(viscous="x"), TypeError,
                             r"Friction\.viscous must be a real number, got 'x'"),
    "Friction.viscous < 0": (lambda: pc.Friction(viscous=-0.1), ValueError,
                             r"Friction\.viscous must be >= 0, got -0\.1"),
    "Friction.coulomb bool": (lambda: pc.Friction(coulomb=True), TypeError,
                              r"Friction\.coulomb must be a real number, got True"),
    "Friction.velocity_scale inf": (lambda: pc.Friction(velocity_scale=INF), ValueError,
                                    r"Friction\.velocity_scale must be finite, got inf"),
    "PlantParams.B bool": (lambda: pc.PlantParams(B=False), TypeError,
                           r"PlantParams\.B must be a real number, got False"),
    "PlantParams.friction dict": (lambda: pc.PlantParams(friction={"coulomb": 0.1}), TypeError,
                                  r"PlantParams\.friction must be a Friction or None"),
    # --- PIParams -----------------------------------------------------------
    "PIParams.delta < 0": (lambda: pc.PIParams(delta=-1.0), ValueError,
                           r"PIParams\.delta must be >= 0, got -1\.0"),
    "PIParams.delta nan": (lambda: pc.PIParams(delta=NAN), ValueError,
                           r"PIParams\.delta must be finite"),
    "PIParams.robust_gain inf": (lambda: pc.PIParams(robust_gain=INF), ValueError,
                                 r"PIParams\.robust_gain must be finite, got inf"),
    "PIParams.Ki str": (lambda: pc.PIParams(Ki="1.1"), TypeError,
                        r"PIParams\.Ki must be a real number, got '1\.1'"),
    "PIParams.feedforward None": (lambda: pc.PIParams(feedforward=None), TypeError,
                                  r"PIParams\.feedforward must be True or False, got None"),
    # --- FilterParams -------------------------------------------------------
    "FilterParams.pole nan": (lambda: pc.FilterParams(pole=NAN), ValueError,
                              r"FilterParams\.pole must be finite, got nan"),
    "FilterParams.pole inf": (lambda: pc.FilterParams(pole=INF), ValueError,
                              r"FilterParams\.pole must be finite, got inf"),
    "FilterParams.pole str": (lambda: pc.FilterParams(pole="100"), TypeError,
                              r"FilterParams\.pole must be a real number, got '100'"),
    "FilterParams.gain inf": (lambda: pc.FilterParams(gain=INF), ValueError,
                              r"FilterParams\.gain must be finite"),
    "FilterParams.gain 0": (lambda: pc.FilterParams(gain=0.0), ValueError,
                            r"FilterParams\.gain must be > 0, got 0\.0"),
    # --- CompensatorParams (test_params covers hidden 0/float, S, Q, k, ...) --
    "CompensatorParams.hidden too many": (
        lambda: pc.CompensatorParams(hidden=MAX_HIDDEN + 1), ValueError,
        rf"CompensatorParams\.hidden must be <= {MAX_HIDDEN}, got {MAX_HIDDEN + 1}"),
    "CompensatorParams.hidden bool": (lambda: pc.CompensatorParams(hidden=True), TypeError,
                                      r"CompensatorParams\.hidden must be an integer, got True"),
    "CompensatorParams.KZ2 < 0": (lambda: pc.CompensatorParams(KZ2=-3.5), ValueError,
                                  r"CompensatorParams\.KZ2 must be >= 0, got -3\.5"),
    "CompensatorParams.KZ3 nan": (lambda: pc.CompensatorParams(KZ3=NAN), ValueError,
                                  r"CompensatorParams\.KZ3 must be finite, got nan"),
    "CompensatorParams.S inf": (lambda: pc.CompensatorParams(S=INF), ValueError,
                                r"CompensatorParams\.S must be finite, got inf"),
    "CompensatorParams.Q str": (lambda: pc.CompensatorParams(Q="9"), TypeError,
                                r"CompensatorParams\.Q must be a real number, got '9'"),
    "CompensatorParams.k nan": (lambda: pc.CompensatorParams(k=NAN), ValueError,
                                r"CompensatorParams\.k must be finite"),
    "CompensatorParams.use_robust None": (
        lambda: pc.CompensatorParams(use_robust=None), TypeError,
        r"CompensatorParams\.use_robust must be True or False, got None"),
    "CompensatorParams.anti_windup 0": (
        lambda: pc.CompensatorParams(anti_windup=0), TypeError,
        r"CompensatorParams\.anti_windup must be True or False, got 0"),
    "CompensatorParams.seed bool": (lambda: pc.CompensatorParams(seed=True), TypeError,
                                    r"CompensatorParams\.seed must be an integer, got True"),
    # --- PaperConfig --------------------------------------------------------
    "PaperConfig.filter wrong": (lambda: pc.PaperConfig(filter=pc.PIParams()), TypeError,
                                 r"PaperConfig\.filter must be a FilterParams, got PIParams"),
    "PaperConfig.pi number": (lambda: pc.PaperConfig(pi=1), TypeError,
                              r"PaperConfig\.pi must be a PIParams, got 1"),
    # --- PiecewiseLinear (test_nonlinearity covers order, signs, nan, str) --
    "PiecewiseLinear 0-d array": (lambda: pc.PiecewiseLinear(np.array(0.5), (1, 1)), TypeError,
                                  r"breakpoints must be a sequence of numbers, got array\(0\.5\)"),
    "PiecewiseLinear set": (lambda: pc.PiecewiseLinear({0.5}, (1, 1)), TypeError,
                            r"breakpoints must be a sequence of numbers, got \{0\.5\}"),
    "PiecewiseLinear None": (lambda: pc.PiecewiseLinear(None, (1,)), TypeError,
                             r"breakpoints must be a sequence of numbers, got None"),
    "PiecewiseLinear generator": (lambda: pc.PiecewiseLinear((x for x in [0.5]), (1, 1)),
                                  TypeError, r"breakpoints must be a sequence of numbers"),
    "PiecewiseLinear nested": (lambda: pc.PiecewiseLinear([[0.5]], (1, 1)), TypeError,
                               r"breakpoints\[0\] must be a real number, got \[0\.5\]"),
    "PiecewiseLinear complex slope": (lambda: pc.PiecewiseLinear((0.5,), (1, 1j)), TypeError,
                                      r"slopes\[1\] must be a real number, got 1j"),
    "PiecewiseLinear slopes dict": (lambda: pc.PiecewiseLinear((0.5,), {0: 1, 1: 1}),
                                    TypeError, r"slopes must be a sequence of numbers"),
    # --- DeadZone, Saturation, Backlash --------------------------------------
    "DeadZone.left str": (lambda: DeadZone("a", 0.2), TypeError,
                          r"DeadZone\.left must be a real number, got 'a'"),
    "DeadZone.right nan": (lambda: DeadZone(-0.1, NAN), ValueError,
                           r"DeadZone\.right must be finite, got nan"),
    "DeadZone.slope_right < 0": (lambda: DeadZone(-0.1, 0.2, slope_right=-1.0), ValueError,
                                 r"DeadZone\.slope_right must be > 0, got -1\.0"),
    "DeadZone.left bool": (lambda: DeadZone(True, 0.2), TypeError,
                           r"DeadZone\.left must be a real number, got True"),
    "Saturation.lower nan": (lambda: Saturation(NAN, 1.0), ValueError,
                             r"Saturation\.lower must be finite, got nan"),
    "Saturation.upper inf": (lambda: Saturation(-1.0, INF), ValueError,
                             r"Saturation\.upper must be finite, got inf"),
    "Saturation.upper str": (lambda: Saturation(-1.0, "1"), TypeError,
                             r"Saturation\.upper must be a real number, got '1'"),
    "Backlash.width str": (lambda: Backlash("0.1"), TypeError,
                           r"Backlash\.width must be a real number, got '0\.1'"),
    "Backlash.slope 0": (lambda: Backlash(0.1, slope=0.0), ValueError,
                         r"Backlash\.slope must be > 0, got 0\.0"),
    "Backlash.initial_output nan": (lambda: Backlash(0.1, initial_output=NAN), ValueError,
                                    r"Backlash\.initial_output must be finite, got nan"),
    "Backlash.time_constant inf": (lambda: Backlash(0.1, time_constant=INF), ValueError,
                                   r"Backlash\.time_constant must be finite, got inf"),
    # --- references -----------------------------------------------------------
    "Sine.amplitude nan": (lambda: Sine(NAN), ValueError,
                           r"Sine\.amplitude must be finite, got nan"),
    "Sine.amplitude str": (lambda: Sine("1"), TypeError,
                           r"Sine\.amplitude must be a real number, got '1'"),
    "Sine.frequency 0": (lambda: Sine(1.0, 0.0), ValueError,
                         r"Sine\.frequency must be > 0, got 0\.0"),
    "Sine.frequency < 0": (lambda: Sine(1.0, -1.0), ValueError,
                           r"Sine\.frequency must be > 0, got -1\.0"),
    "Square.period 0": (lambda: Square(1.0, 0.0), ValueError,
                        r"Square\.period must be > 0, got 0\.0"),
    "Square.period inf": (lambda: Square(1.0, INF), ValueError,
                          r"Square\.period must be finite, got inf"),
    "Square.amplitude nan": (lambda: Square(NAN), ValueError,
                             r"Square\.amplitude must be finite, got nan"),
    "FunctionReference derivative": (lambda: FunctionReference(math.sin, derivative=3.0),
                                     TypeError, r"derivative must be callable or None, got 3\.0"),
    "FunctionReference name": (lambda: FunctionReference(math.sin, name=7), TypeError,
                               r"name must be a str, got 7"),
    "FunctionReference no argument": (lambda: FunctionReference(lambda: 0.0), TypeError,
                                      r"reference\(0\.0\) raised TypeError: .*positional"),
    "FunctionReference raises at 0": (lambda: FunctionReference(_boom), ValueError,
                                      r"reference\(0\.0\) raised ZeroDivisionError"),
    "FunctionReference derivative nan": (
        lambda: FunctionReference(math.sin, derivative=lambda t: NAN), ValueError,
        r"derivative\(0\.0\) must be finite, got nan"),
    "FunctionReference derivative str": (
        lambda: FunctionReference(math.sin, derivative=lambda t: "x"), TypeError,
        r"derivative\(0\.0\) must return a real number, got 'x'"),
    # --- fault scenarios (test_faults covers time < 0, magnitude nan, ...) --
    "StepDisturbance.time str": (lambda: StepDisturbance("1"), TypeError,
                                 r"StepDisturbance\.time must be a real number, got '1'"),
    "StepDisturbance.time nan": (lambda: StepDisturbance(NAN), ValueError,
                                 r"StepDisturbance\.time must be finite, got nan"),
    "StepDisturbance.magnitude inf": (lambda: StepDisturbance(1.0, INF), ValueError,
                                      r"StepDisturbance\.magnitude must be finite, got inf"),
    "StepDisturbance.magnitude bool": (lambda: StepDisturbance(1.0, True), TypeError,
                                       r"StepDisturbance\.magnitude must be a real number"),
    "MeasurementNoise.T_std nan": (lambda: MeasurementNoise(T_std=NAN), ValueError,
                                   r"MeasurementNoise\.T_std must be finite, got nan"),
    "MeasurementNoise.w_std inf": (lambda: MeasurementNoise(w_std=INF), ValueError,
                                   r"MeasurementNoise\.w_std must be finite, got inf"),
    "MeasurementNoise.seed bool": (lambda: MeasurementNoise(seed=True), TypeError,
                                   r"MeasurementNoise\.seed must be an integer, got True"),
    "MeasurementNoise.seed < 0": (lambda: MeasurementNoise(seed=-1), ValueError,
                                  r"MeasurementNoise\.seed must be >= 0, got -1"),
    "MeasurementNoise.sample_time inf": (lambda: MeasurementNoise(sample_time=INF), ValueError,
                                         r"MeasurementNoise\.sample_time must be finite"),
    "MeasurementNoise.sample_time < 0": (lambda: MeasurementNoise(sample_time=-0.01),
                                         ValueError,
                                         r"MeasurementNoise\.sample_time must be > 0, got -0\.01"),
    "ActuatorChange.time nan": (lambda: ActuatorChange(NAN, PAPER), ValueError,
                                r"ActuatorChange\.time must be finite, got nan"),
    "ActuatorChange.time < 0": (lambda: ActuatorChange(-1.0, PAPER), ValueError,
                                r"ActuatorChange\.time must be >= 0, got -1\.0"),
    "ActuatorChange.actuator None": (lambda: ActuatorChange(1.0, None), TypeError,
                                     r"ActuatorChange\.actuator must be a Nonlinearity, got None"),
    "ActuatorChange.scaled scale nan": (lambda: ActuatorChange.scaled(PAPER, 1.0, NAN),
                                        ValueError, r"scale must be finite, got nan"),
    "ActuatorChange.scaled scale < 0": (lambda: ActuatorChange.scaled(PAPER, 1.0, -0.5),
                                        ValueError, r"scale must be > 0, got -0\.5"),
    "ActuatorChange.scaled None": (lambda: ActuatorChange.scaled(None, 1.0, 0.5), TypeError,
                                   r"actuator must be a Nonlinearity, got None"),
    "ActuatorChange.scaled time nan": (lambda: ActuatorChange.scaled(PAPER, NAN, 0.5),
                                       ValueError, r"ActuatorChange\.time must be finite"),
    # --- simulate (test_simulate covers duration, mode, rtol 0, dt, ...) ----
    "simulate method unknown": (lambda: _sim(method="Euler"), ValueError,
                                r"unknown method 'Euler'; use one of RK45, .*LSODA"),
    "simulate rtol >= 1": (lambda: _sim(rtol=1.0), ValueError,
                           r"rtol must be in \[2\.22e-14, 1\), got 1\.0"),
    # below 100 eps the compiled BDF's Newton tolerance passes 1 (it failed as "stiff")
    "simulate rtol tiny": (lambda: _sim(rtol=1e-16), ValueError,
                           r"rtol must be in \[2\.22e-14, 1\), got 1e-16"),
    "simulate rtol nan": (lambda: _sim(rtol=NAN), ValueError, r"rtol must be finite"),
    "simulate atol str": (lambda: _sim(atol="1e-8"), TypeError,
                          r"atol must be a real number, got '1e-8'"),
    "simulate max_step 0": (lambda: _sim(max_step=0.0), ValueError,
                            r"max_step must be > 0, got 0\.0"),
    "simulate max_step inf": (lambda: _sim(max_step=INF), ValueError,
                              r"max_step must be finite, got inf"),
    "simulate duration inf": (lambda: _sim(duration=INF), ValueError,
                              r"duration must be finite, got inf"),
    "simulate duration bool": (lambda: _sim(duration=True), TypeError,
                               r"duration must be a real number, got True"),
    "simulate dt nan": (lambda: _sim(dt=NAN), ValueError, r"dt must be finite, got nan"),
    "simulate too many samples": (lambda: _sim(duration=1e9), ValueError,
                                  rf"asks for 100000000001 output samples; at most {MAX_SAMPLES}"),
    "simulate backend None": (lambda: _sim(backend=None), ValueError,
                              r"unknown backend None"),
    "simulate backend list": (lambda: _sim(backend=["fused"]), ValueError,
                              r"unknown backend \['fused'\]"),
    "simulate on_unbounded": (lambda: _sim(on_unbounded="maybe"), ValueError,
                              r"on_unbounded must be one of warn, raise, ignore, got 'maybe'"),
    "simulate max_steps 0": (lambda: _sim(max_steps=0), ValueError,
                             r"max_steps must be >= 1, got 0"),
    "simulate max_steps float": (lambda: _sim(max_steps=1e5), TypeError,
                                 r"max_steps must be an integer, got 100000\.0"),
    "simulate mode None": (lambda: _sim(mode=None), ValueError, r"unknown mode None"),
    "simulate Sine too large": (lambda: _sim(reference=Sine(10 * SIGNAL_LIMIT)), ValueError,
                                r"Sine\.amplitude must be within ±1e\+12 for a simulation"),
    "simulate reference too large": (lambda: _sim(reference=lambda t: 1e200), ValueError,
                                     r"reference\(0\.0\) w_d must be within ±1e\+12, got 1e\+200"),
    "simulate reference tuple": (lambda: _sim(reference=lambda t: (1.0, 0.0)), TypeError,
                                 r"reference\(0\.0\) must return a real number, got \(1\.0, "),
    "simulate reference complex": (lambda: _sim(reference=lambda t: 1j), TypeError,
                                   r"reference\(0\.0\) must return a real number, got 1j"),
    "simulate Reference subclass nan": (lambda: _sim(reference=_NaNReference()), ValueError,
                                        r"reference\(0\.0\) w_d must be finite, got nan"),
    "simulate Reference subclass scalar": (
        lambda: _sim(reference=_ScalarReference()), TypeError,
        r"reference\(0\.0\) must return \(w_d, dw_d\), got 1\.0"),
    "simulate square wave too fast": (lambda: _sim(reference=Square(1.0, 1e-6)), ValueError,
                                      rf"jump 999999 times in 0\.5 s; at most {MAX_BREAKS}"),
    "simulate noise class": (lambda: _sim(noise=MeasurementNoise), TypeError,
                             r"noise must be a MeasurementNoise, got <class"),
    "simulate noise number": (lambda: _sim(noise=0.01), TypeError,
                              r"noise must be a MeasurementNoise, got 0\.01"),
    "simulate actuator_change number": (lambda: _sim(actuator_change=0.5), TypeError,
                                        r"actuator_change must be an ActuatorChange, got 0\.5"),
    "simulate actuator_change kind": (
        lambda: _sim(actuator_change=ActuatorChange(0.2, Backlash(0.1))), ValueError,
        r"ActuatorChange\.actuator must be of the same kind"),
    "simulate disturbance class": (lambda: _sim(disturbance=3), TypeError,
                                   r"disturbance must be callable t -> T_d, got 3"),
    # --- time_grid, metrics, closed_loop ---------------------------------------
    "time_grid too many": (lambda: time_grid(100.0, 1e-5), ValueError,
                           r"asks for 10000001 output samples"),
    "metrics resp None": (lambda: pc.metrics(None), TypeError,
                          r"resp must be a TimeResponseData from pwlcomp\.simulate, got None"),
    "metrics baseline str": (lambda: pc.metrics(_sim(mode="linear"), "linear"), TypeError,
                             r"baseline must be a TimeResponseData .*, got 'linear'"),
    "metrics t_min nan": (lambda: pc.metrics(_sim(mode="linear"), t_min=NAN), ValueError,
                          r"t_min must be finite, got nan"),
    "metrics t_min str": (lambda: pc.metrics(_sim(mode="linear"), t_min="1"), TypeError,
                          r"t_min must be a real number, got '1'"),
    # issue 20 item 8: a baseline that followed another reference measured nothing (0.87)
    "metrics baseline other reference": (
        lambda: pc.metrics(_sim(mode="nn"), _sim(mode="linear", reference="square")),
        ValueError, r"baseline must follow the same reference as resp: their recorded w_d "
                    r"differ by 1 at t = 0 s \(resp: reference 'sine', baseline: 'square'\)"),
    "metrics baseline other duration": (
        lambda: pc.metrics(_sim(mode="nn"), _sim(mode="linear", duration=1.0)), ValueError,
        r"baseline must be on the same time grid as resp: resp has 51 samples to t = 0\.5 s, "
        r"baseline 101 to t = 1 s"),
    "metrics baseline other amplitude": (
        lambda: pc.metrics(_sim(mode="nn"), _sim(mode="linear", reference=Sine(2.0))),
        ValueError, r"their recorded w_d differ by 0\.479 at t = 0\.5 s \(resp: reference "
                    r"'sine', baseline: 'sine'\)"),
    "closed_loop unknown keyword": (lambda: pc.closed_loop(pc.PaperConfig(), "nn", gain=2),
                                    TypeError, r"unexpected keyword argument 'gain'"),
    "closed_loop noise": (lambda: pc.closed_loop(pc.PaperConfig(), "pwl", noise="loud"),
                          TypeError, r"noise must be a MeasurementNoise, got 'loud'"),
    # --- sweep and monte_carlo (test_sweep covers mode, duration, errors, ...) --
    "sweep duration nan": (lambda: pc.sweep([pc.PaperConfig()], duration=NAN, progress=False),
                           ValueError, r"duration must be finite, got nan"),
    "sweep unknown simulate keyword": (
        lambda: pc.sweep([pc.PaperConfig()], duration=0.5, progress=False, spam=1),
        TypeError, r"unexpected keyword argument 'spam'"),
    "sweep bad simulate value": (
        lambda: pc.sweep([pc.PaperConfig()], mode="pwl", duration=0.5, progress=False,
                         method="Euler"), ValueError, r"unknown method 'Euler'"),
    "sweep reference unknown": (
        lambda: pc.sweep([pc.PaperConfig()], duration=0.5, progress=False, reference="ramp"),
        ValueError, r"unknown reference 'ramp'"),
    "monte_carlo n float": (lambda: pc.monte_carlo(n=1.5, progress=False), TypeError,
                            r"n must be an integer, got 1\.5"),
    "monte_carlo bound nan": (lambda: pc.monte_carlo(n=1, bound=NAN, progress=False),
                              ValueError, r"bound must be finite, got nan"),
    "monte_carlo seed < 0": (lambda: pc.monte_carlo(n=1, seed=-1, progress=False), ValueError,
                             r"seed must be >= 0, got -1"),
    "monte_carlo spread_B nan": (lambda: pc.monte_carlo(n=1, spread_B=NAN, progress=False),
                                 ValueError, r"spread_B must be finite, got nan"),
    "monte_carlo config": (lambda: pc.monte_carlo("paper", n=1, progress=False), TypeError,
                           r"config must be a PaperConfig, got 'paper'"),
    "monte_carlo duration 0": (lambda: pc.monte_carlo(n=1, duration=0.0, progress=False),
                               ValueError, r"duration must be > 0, got 0\.0"),
}



# --- a user's subclasses: kernels both backends can trust, or a clear refusal --
class _KernelReference(Reference):
    """A Reference subclass that declares a compiled ``kernel`` of its own."""

    def __init__(self, kernel):
        self.kernel = kernel

    def __call__(self, t):
        return 0.0, 0.0


class _Cubic(pc.Nonlinearity):
    """``T = u**3``: a __call__ but no kernel(), which both backends compute from."""

    def __call__(self, u):
        return u ** 3


class _DoubledMap(pc.PiecewiseLinear):
    """Overrides __call__ only: the backends would silently simulate the parent."""

    def __call__(self, u):
        return 2 * super().__call__(u)


class _GivenKernel(pc.Nonlinearity):
    def __init__(self, kernel):
        self._kernel = kernel

    def kernel(self):
        return self._kernel


_K = PAPER.kernel()


def _actuator(act):
    return lambda: pc.PaperConfig(actuator=act)


API.update({
    # references: a malformed kernel would make the compiled code read out of bounds
    "Reference kernel unknown code": (lambda: _sim(reference=_KernelReference((7, (1.0, 1.0)))),
                                      TypeError, r"_KernelReference\.kernel: unknown code 7"),
    "Reference kernel bool code": (lambda: _sim(reference=_KernelReference((True, (1, 1)))),
                                   TypeError, r"_KernelReference\.kernel: unknown code True"),
    "Reference kernel too few params": (
        lambda: _sim(reference=_KernelReference((0, (1.0,)))), TypeError,
        r"_KernelReference\.kernel: code 0 takes 2 parameters, got 1: \(0, \(1\.0,\)\)"),
    "Reference kernel too many params": (
        lambda: _sim(reference=_KernelReference((1, (1.0, 2.0, 3.0))), backend="blocks"),
        TypeError, r"_KernelReference\.kernel: code 1 takes 2 parameters, got 3"),
    "Reference kernel non-number": (
        lambda: _sim(reference=_KernelReference((0, ("a", 1.0)))), TypeError,
        r"_KernelReference\.kernel must be \(code, params\) with finite real params or None, "
        r"got \(0, \('a', 1\.0\)\)"),
    "Reference kernel nan": (
        lambda: _sim(reference=_KernelReference((0, (NAN, 1.0)))), TypeError,
        r"_KernelReference\.kernel must be .*got \(0, \(nan, 1\.0\)\)"),
    "Reference kernel not a pair": (lambda: _sim(reference=_KernelReference(3)), TypeError,
                                    r"_KernelReference\.kernel must be \(code, params\).*got 3"),
    # actuator maps: non-numbers are a TypeError, never a silent 1.3 or nan
    "PiecewiseLinear call str": (lambda: PAPER("1.0"), TypeError,
                                 r"u must be a real number or an array of real numbers, "
                                 r"got '1\.0'"),
    "PiecewiseLinear call None": (lambda: PAPER(None), TypeError,
                                  r"u must be a real number or an array .*, got None"),
    "PiecewiseLinear call bool": (lambda: PAPER(True), TypeError,
                                  r"u must be a real number or an array .*, got True"),
    "PiecewiseLinear call complex": (lambda: PAPER(1 + 2j), TypeError,
                                     r"u must be a real number or an array .*, got \(1\+2j\)"),
    "PiecewiseLinear call mixed list": (lambda: PAPER([0.1, "a"]), TypeError,
                                        r"u must be a real number or an array .*, "
                                        r"got \[0\.1, 'a'\]"),
    "PiecewiseLinear inverse str": (lambda: PAPER.inverse("1"), TypeError,
                                    r"T must be a real number or an array .*, got '1'"),
    "PiecewiseLinear inverse None": (lambda: PAPER.inverse(None), TypeError,
                                     r"T must be a real number or an array .*, got None"),
    "PiecewiseLinear slope None": (lambda: PAPER.slope(None), TypeError,
                                   r"u must be a real number or an array .*, got None"),
    "PiecewiseLinear slope str": (lambda: PAPER.slope("0.1"), TypeError,
                                  r"u must be a real number or an array .*, got '0\.1'"),
    "DeadZone call str": (lambda: DeadZone(-0.1, 0.2)("0.3"), TypeError,
                          r"u must be a real number or an array .*, got '0\.3'"),
    "Saturation inverse None": (lambda: Saturation(-1.0, 1.0).inverse(None), TypeError,
                                r"T must be a real number or an array .*, got None"),
    "Backlash output u str": (lambda: Backlash(0.1).output(0.0, "1"), TypeError,
                              r"u must be a real number, got '1'"),
    "Backlash output memory None": (lambda: Backlash(0.1).output(None, 0.2), TypeError,
                                    r"memory must be a real number, got None"),
    "Backlash inverse T str": (lambda: Backlash(0.1).inverse("1"), TypeError,
                               r"T must be a real number, got '1'"),
    "Backlash call": (lambda: Backlash(0.1)(0.2), TypeError,
                      r"Backlash has memory: use a simulation"),
    # a custom actuator: said at construction what a subclass must provide
    "actuator without kernel": (_actuator(_Cubic()), TypeError,
                                r"PaperConfig\.actuator: _Cubic must provide kernel\(\) -> "
                                r"pwlcomp\.nonlinearity\.ActuatorKernel"),
    "actuator __call__ without kernel": (
        _actuator(_DoubledMap((0.5,), (1.0, 2.0))), TypeError,
        r"PaperConfig\.actuator: _DoubledMap overrides __call__ but not kernel\(\)"),
    "actuator kernel a tuple": (
        _actuator(_GivenKernel(tuple(_K))), TypeError,
        r"PaperConfig\.actuator: _GivenKernel\.kernel\(\) must return an ActuatorKernel"),
    "actuator kernel values too short": (
        _actuator(_GivenKernel(_K._replace(values=_K.values[:2]))), TypeError,
        r"PaperConfig\.actuator\.kernel\(\): needs len\(values\) == len\(knots\) and "
        r"len\(slopes\) == len\(knots\) \+ 1, got 3, 2, 4"),
    "actuator kernel slopes too short": (
        _actuator(_GivenKernel(_K._replace(slopes=_K.slopes[:3]))), TypeError,
        r"PaperConfig\.actuator\.kernel\(\): needs .*, got 3, 3, 3"),
    "actuator kernel int knots": (
        _actuator(_GivenKernel(_K._replace(knots=np.array([-1, 0, 1])))), TypeError,
        r"PaperConfig\.actuator\.kernel\(\)\.knots must be a 1-d float64 array, got array"),
    "actuator kernel 2-d slopes": (
        _actuator(_GivenKernel(_K._replace(slopes=_K.slopes.reshape(2, 2)))), TypeError,
        r"PaperConfig\.actuator\.kernel\(\)\.slopes must be a 1-d float64 array"),
    "actuator kernel unknown kind": (
        _actuator(_GivenKernel(_K._replace(kind=5))), TypeError,
        r"PaperConfig\.actuator\.kernel\(\)\.kind must be one of \[0, 1\], got 5"),
    "actuator play kernel params": (
        _actuator(_GivenKernel(Backlash(0.1).kernel()._replace(params=np.zeros(2)))), TypeError,
        r"PaperConfig\.actuator\.kernel\(\)\.params must have 3 element\(s\) for kind 1, "
        r"got 2"),
    "actuator play kernel without state": (
        _actuator(_GivenKernel(Backlash(0.1).kernel())), TypeError,
        r"PaperConfig\.actuator: a play kernel needs nstates == 1, got 0"),
    # numbers beyond the float range: a named ValueError, not an OverflowError
    "PlantParams.M 400 digits": (lambda: pc.PlantParams(M=10**400), ValueError,
                                 r"PlantParams\.M must be finite, got 100000000000\.\.\. "
                                 r"\(an integer of 401 digits\)"),
    "PIParams.Kp -400 digits": (lambda: pc.PIParams(Kp=-(10**400)), ValueError,
                                r"PIParams\.Kp must be finite, got -10000000000\.\.\."),
    "Sine.amplitude 400 digits": (lambda: Sine(10**400), ValueError,
                                  r"Sine\.amplitude must be finite, got 1000"),
    "CompensatorParams.hidden 400 digits": (
        lambda: pc.CompensatorParams(hidden=10**400), ValueError,
        r"CompensatorParams\.hidden must be <= \d+, got 100000000000\.\.\. \(an integer"),
    "simulate reference 400 digits": (lambda: _sim(reference=lambda t: 10**400), ValueError,
                                      r"reference\(0\.0\) must be finite"),
    "simulate dt subnormal": (lambda: _sim(dt=5e-324), ValueError,
                              r"duration / dt = 0\.5 / 5e-324 asks for more than 1e308 output "
                              r"samples; at most"),
    "simulate dt 1e-300": (lambda: _sim(dt=1e-300), ValueError,
                           r"duration / dt = 0\.5 / 1e-300 asks for 5e\+299 output samples"),
    # issue 20 item 18: the suggestion was the value given ("use duration = 20 or 20.001")
    "simulate sampled Ts float32": (
        lambda: _sim(config=pc.PaperConfig(sampling=pc.SamplingParams(np.float32(1e-3)))),
        ValueError, r"duration = 0\.5 is not a whole number of samples of Ts = "
                    r"0\.0010000000474974513 \(499\.999976251 samples\); use duration = "
                    r"0\.499000023701 or 0\.500000023749, or Ts = 0\.001 \(duration / 500\); "
                    r"Ts = 0\.0010000000474974513 is 0\.001 rounded to float32 "
                    r"\(numpy\.float32\): pass Ts = 0\.001 as a Python float"),
    # ... and w_quantum = 5e-324 "diverged": every quantised reading was nan
    "SamplingParams.w_quantum subnormal": (
        lambda: pc.SamplingParams(1e-3, w_quantum=5e-324), ValueError,
        r"SamplingParams\.w_quantum must be 0 \(exact measurements\) or >= 1e-290, got "
        r"5e-324: Q\(v\) = q floor\(v/q \+ 1/2\) overflows"),
    "SamplingParams.T_quantum tiny": (
        lambda: pc.SamplingParams(1e-3, T_quantum=1e-300), ValueError,
        r"SamplingParams\.T_quantum must be 0 \(exact measurements\) or >= 1e-290"),
    # ... and "got 100.0, 4.0": where the 4.0 comes from
    "AdaptiveInverseParams slope_min above the default max": (
        lambda: _sim(config=pc.PaperConfig(adaptive_inverse=pc.AdaptiveInverseParams(
            slope_min=100.0)), mode="adaptive_inverse"), ValueError,
        r"got slope_min = 100\.0, slope_max = 4\.0 \(not set: twice the actuator's largest "
        r"slope, 2\); set the other bound too"),
    "simulate sampled Ts subnormal": (
        lambda: _sim(config=pc.PaperConfig(sampling=pc.SamplingParams(5e-324))), ValueError,
        r"duration / sampling\.Ts = 0\.5 / 5e-324 asks for more than 1e308 samples"),
})


@pytest.mark.parametrize("cfg", [
    pc.PaperConfig(plant=pc.PlantParams(M=1e300)),      # q = e^(sigma T/2) rounds to 1
    pc.PaperConfig(actuator=pc.PiecewiseLinear((0.0,), (1e-16, 1.0))),  # a pole at -1e-16
    pc.PaperConfig(actuator=pc.PiecewiseLinear((0.0,), (1e-300, 1.0))),
], ids=["M 1e300", "slope 1e-16", "slope 1e-300"])
def test_extreme_but_valid_values_run(cfg):
    """These used to end in a ZeroDivisionError inside l1_norm after a good run."""
    resp = _sim(config=cfg)
    assert resp.bounded and math.isfinite(resp.w_bound) and resp.w_bound > 0


# inputs that run, but whose result would not be what was asked: a warning
# (an OutputGridWarning, a PwlcompWarning; one line in the CLI) that says so
WARNS = {
    "dt does not divide duration": (
        lambda: _sim(duration=20.0, dt=0.03),
        r"dt = 0\.03 does not divide duration = 20\.0: the output grid has 668 samples spaced "
        r"0\.029985 s"),
    "time_grid dt does not divide": (lambda: time_grid(1.0, 0.3),
                                     r"dt = 0\.3 does not divide duration = 1\.0: the output "
                                     r"grid has 4 samples spaced 0\.333333 s"),
    "Sine above Nyquist": (lambda: _sim(reference=Sine(1.0, 400.0)),
                           r"Sine\.frequency = 400 rad/s is above the Nyquist frequency "
                           r"pi/dt = 314\.159 rad/s of the output grid \(dt = 0\.01 s\).*aliased"),
    "Sine above Nyquist, dt given": (lambda: _sim(reference=Sine(1.0, 40.0), dt=0.1),
                                     r"Sine\.frequency = 40 rad/s is above .* 31\.4159 rad/s"),
    "Square faster than the grid": (lambda: _sim(reference=Square(1.0, 0.015)),
                                    r"Square\.period = 0\.015 s has half-periods shorter than "
                                    r"the output grid's spacing \(dt = 0\.01 s\)"),
    # issue 20 item 7: the deviation after a jump falls between the samples of dt = 0.01
    "metrics of a square wave on a coarse grid": (
        lambda: pc.metrics(_sim(mode="nn", reference="square", duration=6.0),
                           _sim(mode="linear", reference="square", duration=6.0)),
        r"the output grid \(dt = 0\.01 s\) is coarser than half the loop's fastest time "
        r"constant \(0\.00981 s: .*the deviation's transient after each jump is sampled, not "
        r"resolved.*simulate with dt <= 0\.0025 s to resolve it"),
    "Sine above Nyquist, sampled": (
        lambda: _sim(config=pc.PaperConfig(sampling=pc.SamplingParams(0.01)),
                     reference=Sine(1.0, 400.0)),
        r"Sine\.frequency = 400 rad/s is above the Nyquist frequency .*\(dt = 0\.01 s\)"),
}


@pytest.mark.parametrize("case", list(WARNS), ids=list(WARNS))
def test_api_warns(case):
    factory, match = WARNS[case]
    with pytest.warns(pc.OutputGridWarning, match=match):
        factory()
    assert issubclass(pc.OutputGridWarning, pc.PwlcompWarning)


@pytest.mark.parametrize("kwargs", [
    {"reference": "square", "duration": 6.0, "dt": 0.002},   # dt below half of 9.8 ms
    {"reference": "sine", "duration": 6.0},                  # no jump: nothing to resolve
    {"reference": "square", "duration": 4.0},                # the first jump is at 5 s
    {"reference": "square", "duration": 6.0,                 # sampled: its samples are all
     "config": pc.design_for_sampling(None, 0.01)},
], ids=["square, fine dt", "sine", "square before its jump", "sampled"])
def test_metrics_quiet_where_the_grid_resolves_the_deviation(kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("error", pc.OutputGridWarning)
        m = pc.metrics(_sim(mode="nn", **kwargs), _sim(mode="linear", **kwargs))
    assert m["rms_deviation"] > 0


def test_metrics_warning_changes_no_number():
    """Item 7 must not change the default metrics: the same numbers, with the warning."""
    nn = _sim(mode="nn", reference="square", duration=6.0)
    lin = _sim(mode="linear", reference="square", duration=6.0)
    with pytest.warns(pc.OutputGridWarning):
        m = pc.metrics(nn, lin)
    dw = nn.outputs["w"] - lin.outputs["w"]
    assert m["rms_deviation"] == float(np.sqrt(np.mean(dw ** 2)))
    assert nn.fast_time_constant == pytest.approx(0.0098076, rel=1e-4)
    assert nn.jumps.tolist() == [5.0]


def _sleepy(seconds):
    """A reference read from slow hardware, say (FunctionReference calls it three
    times per value: w_d and a central difference)."""
    def ref(t):
        time.sleep(seconds)
        return math.sin(t)
    return ref


def _abort_at_once(**kwargs):
    """The warning comes before the run; one solver step is enough to see it."""
    with pytest.raises(pc.SimulationError, match="gave up after 1 solver steps"):
        _sim(duration=20.0, max_steps=1, **kwargs)


_L32 = pc.PaperConfig(compensator=pc.CompensatorParams(hidden=32))
SLOW = {
    "sleeping reference": (
        lambda: _abort_at_once(mode="nn", reference=_sleepy(0.01)),
        r"slow run ahead: the reference takes 0\.0[3-9]\d* s per call \(timed before the run\)"
        r" and a 20 s run of mode 'nn' on the fused backend calls it about 5e\+03 times: "
        r"about \d+ min \(a pwlcomp\.Sine/Square, or a precomputed interpolation"),
    "sleeping reference, blocks": (
        lambda: _abort_at_once(mode="pwl", reference=_sleepy(0.001), backend="blocks"),
        r"on the blocks backend calls it about 2\.6e\+04 times: about \d+ (s|min)"),
    "hidden 32 on blocks": (
        lambda: _abort_at_once(mode="nn", config=_L32, backend="blocks"),
        r"slow run ahead: the blocks backend integrates the 229-state nn loop \(hidden = 32\) "
        r"through python-control: about 84 s for 20 s"),
}


@pytest.mark.parametrize("case", list(SLOW), ids=list(SLOW))
def test_api_says_a_slow_run_up_front(case):
    factory, match = SLOW[case]
    with pytest.warns(pc.SlowRunWarning, match=match):
        factory()


@pytest.mark.parametrize("kwargs", [
    {"mode": "nn", "reference": math.sin},                        # a quick Python callable
    {"mode": "nn", "backend": "blocks"},                          # 8 nodes: 7 s
    {"mode": "nn", "config": _L32},                               # fused: seconds
], ids=["fast callable", "hidden 8 on blocks", "hidden 32 on fused"])
def test_no_slow_run_warning_for_a_quick_run(kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("error", pc.SlowRunWarning)
        _abort_at_once(**kwargs)


def _many_slopes(n):
    return pc.PiecewiseLinear(tuple(np.linspace(-1.0, 1.0, n - 1)),
                              tuple(1.0 + k / n for k in range(n)))


@pytest.mark.parametrize("call", [pc.analyze, lambda cfg: __import__(
    "pwlcomp.studies.plots", fromlist=["analysis_figure"]).analysis_figure(cfg)],
    ids=["analyze", "analysis_figure"])
def test_analyze_too_many_slopes(call):
    from pwlcomp.analysis.linear import MAX_ANALYZED_SLOPES

    cfg = pc.PaperConfig(actuator=_many_slopes(MAX_ANALYZED_SLOPES + 1))
    with pytest.raises(ValueError, match=rf"config\.actuator has {MAX_ANALYZED_SLOPES + 1} "
                       rf"segments with {MAX_ANALYZED_SLOPES + 1} distinct slopes; analyze "
                       rf"linearises the loop once per distinct slope, at most "
                       rf"{MAX_ANALYZED_SLOPES} .*analyze_segment\(config, m\)"):
        call(cfg)


def test_analyze_too_many_slopes_says_seconds():
    """Item 18: 65 slopes "would take about 0 min" (4.6 s)."""
    cfg = pc.PaperConfig(actuator=_many_slopes(65))
    with pytest.raises(ValueError, match=r"65 distinct slopes; .*these would take about 5 s\)"):
        pc.analyze(cfg)


def test_cli_analyze_3000_breakpoints(capsys, tmp_path):
    """The issue's actuator: refused in about a second instead of four minutes of work."""
    b = np.linspace(-1.0, 1.0, 3000)
    path = tmp_path / "fine.toml"
    path.write_text("[actuator]\nbreakpoints = [" + ", ".join(map(repr, b.tolist()))
                    + "]\nslopes = [" + ", ".join(repr(1.0 + k / 3001) for k in range(3001))
                    + "]\n", encoding="utf-8")
    status, out, err = _run(capsys, "analyze", "--config", str(path))
    assert status == 2 and out == ""
    _one_line(err, "pwlcomp analyze: error: config.actuator has 3001 segments with 3001 "
              "distinct slopes", "these would take about 4 min")


@pytest.mark.parametrize("kwargs", [
    {"duration": 2.345},                              # the default spacing, rounded quietly
    {"duration": 1.0, "dt": 0.1},                     # 0.1 divides 1.0 (to rounding)
    {"reference": Sine(1.0, 300.0)},                  # just below pi/0.01
    {"reference": Square(1.0, 0.02)},                 # half-period = dt
], ids=["default dt", "dividing dt", "sine below Nyquist", "square at dt"])
def test_no_grid_warning_when_the_grid_is_faithful(kwargs):
    with warnings.catch_warnings():
        warnings.simplefilter("error", pc.OutputGridWarning)
        _sim(**kwargs)

@pytest.mark.parametrize("case", list(API), ids=list(API))
def test_api_bad_input(case):
    factory, exc, match = API[case]
    with pytest.raises(exc, match=match):
        factory()


# every dataclass refuses an unknown keyword (test_params does the parameter sets)
UNKNOWN = [
    (pc.Friction, {}), (pc.PiecewiseLinear, {"breakpoints": (), "slopes": (1.0,)}),
    (DeadZone, {"left": -0.1, "right": 0.1}), (Saturation, {"lower": -1.0, "upper": 1.0}),
    (Backlash, {"width": 0.1}), (Sine, {}), (Square, {}), (StepDisturbance, {}),
    (MeasurementNoise, {}), (ActuatorChange, {"time": 1.0, "actuator": PAPER}),
]


@pytest.mark.parametrize("cls, required", UNKNOWN, ids=[c.__name__ for c, _ in UNKNOWN])
def test_unknown_keyword(cls, required):
    cls(**required)  # the required arguments alone are fine
    with pytest.raises(TypeError, match="unexpected keyword argument 'gian'"):
        cls(**required, gian=1.0)


REPLACE = [
    (Sine(), {"frequency": -1.0}, ValueError, r"Sine\.frequency must be > 0"),
    (StepDisturbance(), {"magnitude": NAN}, ValueError, r"StepDisturbance\.magnitude must be"),
    (MeasurementNoise(), {"seed": 2.0}, TypeError, r"MeasurementNoise\.seed must be an int"),
    (Backlash(0.1), {"width": -0.1}, ValueError, r"Backlash\.width must be > 0"),
    (PAPER, {"slopes": (1.0, 1.0, 0.0, 1.0)}, ValueError, r"slopes\[2\] must be > 0"),
]


@pytest.mark.parametrize("obj, change, exc, match", REPLACE,
                         ids=[type(o).__name__ for o, *_ in REPLACE])
def test_replace_revalidates(obj, change, exc, match):
    with pytest.raises(exc, match=match):
        dataclasses.replace(obj, **change)


# ---------------------------------------------------------------------------
# config files: gaps of test_config (an unhashable kind, the hidden-node cap)
# ---------------------------------------------------------------------------
@pytest.mark.parametrize(("text", "key", "match"), [
    ("[actuator]\nkind = [1]\n", "actuator.kind", r"unknown actuator kind \[1\]"),
    ("[actuator]\nkind = 3\n", "actuator.kind", "unknown actuator kind 3"),
    ("[compensator]\nhidden = 100000\n", "compensator.hidden",
     rf"must be <= {MAX_HIDDEN}, got 100000: the loop has 7 L \+ 5 states"),
    ("[compensator]\nhidden = 256\n", "compensator.hidden",  # 4 minutes per 20 s run
     rf"must be <= {MAX_HIDDEN}, got 256: .*a 20 s run of a larger network takes over a "
     "minute"),
    ("[compensator]\nuse_robust = \"no\"\n", "compensator.use_robust", "must be True or False"),
    ("[pi]\nKp = 1979-05-27\n", "pi.Kp", "must be a real number, got datetime"),
    ("[plant]\nM = 1e400\n", "plant.M", "must be finite, got inf"),
    ("[plant]\nM = 1" + "0" * 400 + "\n", "plant.M",
     r"must be finite, got 100000000000\.\.\. \(an integer of 401 digits\)"),
    ("[plant]\nfriction = {coulomb = \"a\"}\n", "plant.friction.coulomb", "must be a real"),
    ("[filter]\ngain = -100\n", "filter.gain", "must be > 0, got -100"),
    ("[actuator]\nbreakpoints = [0, [1]]\nslopes = [1, 2, 3]\n", "actuator.breakpoints[1]",
     "must be a real number"),
    ("[actuator]\nkind = \"Backlash\"\nwidth = 0.1\ninitial_output = 1\n",
     "actuator.initial_output", "must lie in the play"),
    ("[actuator]\nkind = \"Saturation\"\nlower = -1\n", "actuator.upper", "missing"),
])
def test_config_gaps(text, key, match):
    with pytest.raises(ConfigError, match=match) as info:
        loads_config(text, source="f.toml")
    assert info.value.key == key and str(info.value).startswith(f"f.toml: {key}: ")


# ---------------------------------------------------------------------------
# the command line: non-zero exit, one line, no traceback
# ---------------------------------------------------------------------------
def _run(capsys, *argv):
    try:
        status = main(list(argv))
    except SystemExit as exc:
        status = exc.code
    out, err = capsys.readouterr()
    return status, out, err


def _one_line(err, *needles):
    lines = err.splitlines()
    assert len(lines) == 1 and "Traceback" not in err, err
    for n in needles:
        assert n in lines[0], lines[0]


@pytest.mark.parametrize(("argv", "status", "needles"), [
    (["simulate", "--duration", "1e9"], 2, ["asks for 100000000001 output samples"]),
    (["simulate", "--duration", "1e400"], 2, ["argument --duration", "got '1e400'"]),
    (["simulate", "--duration", ""], 2, ["argument --duration", "number of seconds"]),
    (["simulate", "--mode"], 2, ["argument --mode", "expected one argument"]),
    (["simulate", "--json", "extra"], 2, ["unrecognized arguments: extra"]),
    (["reproduce", "--quiet", "--quiet", "--duration", "x"], 2, ["argument --duration"]),
    (["analyze", "--plot", ".png"], 2, ["argument --plot", "needs a file extension"]),
    (["simulate", "--method", "Euler"], 2, ["argument --method: invalid choice: 'Euler'",
                                            "'RK45'", "'LSODA'"]),
    (["reproduce", "--method", "lsoda"], 2, ["argument --method: invalid choice: 'lsoda'"]),
    (["simulate", "--method"], 2, ["argument --method: expected one argument"]),
    (["analyze", "--method", "BDF"], 2, ["unrecognized arguments: --method BDF"]),
    (["reproduce", "--out", ""], 2, ["argument --out: must name a folder, got an empty string"]),
    (["reproduce", "--out", "   "], 2, ["argument --out: must name a folder"]),
    # issue 20 item 18: "expected at least one argument" (argparse took -1e-3 for an option)
    (["deploy", "--Ts", "-1e-3"], 2, ["argument --Ts: must be a positive, finite number of "
                                      "seconds, got '-1e-3'"]),
    (["simulate", "--duration", "-2.5e1"], 2, ["argument --duration: must be a positive",
                                               "got '-2.5e1'"]),
    # ... and "use a larger dt", where the command has no dt
    (["simulate", "--duration", "1e6"], 2,
     ["argument --duration: 1e+06 s asks for 100000001 output samples (one every 0.01 s); at "
      "most 1000000: use --duration <= 9999.99"]),
    (["deploy", "--duration", "1e6"], 2,
     ["argument --duration: 1e+06 s asks for 10000000001 samples at --Ts 0.0001 s; at most "
      "1000000: use --duration <= 99.9999 or longer sample times"]),
])
def test_cli_bad_arguments(capsys, argv, status, needles):
    got, out, err = _run(capsys, *argv)
    assert got == status and out == ""
    _one_line(err, *needles)


def test_cli_out_empty_writes_nothing_here(capsys, tmp_path, monkeypatch):
    """--out '' used to write the ten files into the current directory."""
    monkeypatch.chdir(tmp_path)
    status, out, err = _run(capsys, "reproduce", "--duration", "0.5", "--out", "")
    assert status == 2 and out == ""
    _one_line(err, "pwlcomp reproduce: error: argument --out: must name a folder")
    assert list(tmp_path.iterdir()) == []


def test_cli_stiff_failure_names_the_method_option(capsys, tmp_path):
    """M = 1e-9: LSODA fails on the linear baseline; the hint is the command's --method.

    (The default, the fused backend's compiled BDF, gets through.)"""
    path = tmp_path / "light.toml"
    path.write_text("[plant]\nM = 1e-9\n", encoding="utf-8")
    status, out, err = _run(capsys, "simulate", "--config", str(path), "--duration", "1",
                            "--method", "LSODA")
    assert status == 1 and out == ""
    _one_line(err, "simulation of mode 'linear' failed at t = 0 s",
              "--method Radau or --method BDF may get through")
    assert "method='Radau'" not in err


@pytest.mark.parametrize("sub", ["simulate", "analyze"])
def test_cli_stdout_closed(capsys, monkeypatch, sub):
    """``pwlcomp simulate --json >&-``: Python's sys.stdout is None (was AttributeError)."""
    monkeypatch.setattr(sys, "stdout", None)
    status, _, err = _run(capsys, sub, "--json")
    assert status == 2
    _one_line(err, f"pwlcomp {sub}: error: standard output is closed, and pwlcomp {sub} "
              "prints its results there")


class _FullDisk:
    """A standard output on a full disk."""

    def write(self, text):
        raise OSError(28, "No space left on device")

    def flush(self):
        pass


def test_cli_stdout_full(capsys, monkeypatch):
    monkeypatch.setattr(sys, "stdout", _FullDisk())
    status, _, err = _run(capsys, "analyze", "--json")
    assert status == 2
    _one_line(err, "pwlcomp analyze: error: cannot write to standard output: No space left "
              "on device")


@pytest.mark.skipif(not os.path.exists("/dev/full"), reason="no /dev/full")
def test_cli_stdout_dev_full_is_one_line():
    """The real descriptor: no second message from the flush at exit."""
    with open("/dev/full", "w") as full:
        proc = subprocess.run([sys.executable, "-m", "pwlcomp", "analyze", "--json"],
                              stdout=full, stderr=subprocess.PIPE, text=True, timeout=9)
    assert proc.returncode == 2
    _one_line(proc.stderr, "cannot write to standard output: No space left on device")


@pytest.mark.skipif(os.name != "posix", reason="closes a descriptor in the child")
def test_cli_stdout_descriptor_closed():
    proc = subprocess.run([sys.executable, "-m", "pwlcomp", "simulate", "--json"],
                          stderr=subprocess.PIPE, text=True, timeout=9,
                          preexec_fn=lambda: os.close(1))  # noqa: PLW1509
    assert proc.returncode == 2
    _one_line(proc.stderr, "error: standard output is closed")


def test_cli_analyze_p_only_loop(capsys, tmp_path):
    """[pi] Ki = 0: analysed as the first-order loop it is, without a warning (used to
    print four RuntimeWarnings, then fail in python-control's step_info)."""
    path = tmp_path / "p_only.toml"
    path.write_text("[pi]\nKi = 0\n", encoding="utf-8")
    status, out, err = _run(capsys, "analyze", "--config", str(path), "--json")
    assert status == 0 and err == ""
    import json

    segments = json.loads(out)["segments"]
    assert [len(s["poles"]) for s in segments] == [1, 1, 1, 1]
    assert all(s["stable"] and s["step"]["SettlingTime"] > 0 for s in segments)
    status, out, err = _run(capsys, "analyze", "--config", str(path))
    assert status == 0 and err == "" and "note: P-only (Ki = 0)" in out


def test_cli_out_is_an_existing_file(capsys, tmp_path):
    target = tmp_path / "results"
    target.write_text("not a folder", encoding="utf-8")
    status, out, err = _run(capsys, "reproduce", "--duration", "0.5", "--out", str(target))
    assert status == 2 and out == ""
    _one_line(err, "argument --out: cannot create folder", str(target))
    assert target.read_text(encoding="utf-8") == "not a folder"


def test_cli_config_through_a_file(capsys, tmp_path):
    """Unreadable for root too: a path that goes through a regular file."""
    blocker = tmp_path / "f.toml"
    blocker.write_text("", encoding="utf-8")
    path = blocker / "cfg.toml"
    status, _, err = _run(capsys, "simulate", "--config", str(path))
    assert status == 2
    _one_line(err, f"argument --config: {path}: cannot read config file: Not a directory")


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0,
                    reason="root reads a file whatever its mode")
def test_cli_config_without_read_permission(capsys, tmp_path):
    path = tmp_path / "secret.toml"
    path.write_text("[pi]\nKp = 1\n", encoding="utf-8")
    path.chmod(0)
    try:
        status, _, err = _run(capsys, "analyze", "--config", str(path))
    finally:
        path.chmod(0o600)
    assert status == 2
    _one_line(err, f"{path}: cannot read config file: Permission denied")


@pytest.mark.skipif(not hasattr(os, "geteuid") or os.geteuid() == 0,
                    reason="root writes into a folder whatever its mode")
def test_cli_out_folder_not_writable(capsys, tmp_path):
    folder = tmp_path / "ro"
    folder.mkdir()
    folder.chmod(0o500)
    try:
        status, _, err = _run(capsys, "reproduce", "--duration", "0.5", "--out", str(folder))
    finally:
        folder.chmod(0o700)
    assert status == 2
    _one_line(err, "argument --out", "is not writable")


def _fifo(tmp_path):
    if not hasattr(os, "mkfifo"):
        pytest.skip("no named pipes here")
    path = tmp_path / "pipe.toml"
    os.mkfifo(path)
    return path


def test_config_fifo_is_refused_without_blocking(tmp_path):
    """Opening a FIFO for reading waits for a writer for ever: refused before that."""
    path, result = _fifo(tmp_path), []

    def load():
        try:
            load_config(path)
        except ConfigError as exc:
            result.append(exc)

    reader = threading.Thread(target=load, daemon=True)  # a hang must not block exit
    reader.start()
    reader.join(timeout=9)
    assert not reader.is_alive(), "load_config blocked on a FIFO"
    assert len(result) == 1 and result[0].key is None
    assert str(result[0]) == (f"{path}: is a named pipe (FIFO), not a regular file; a config "
                              "file is a TOML text file")


def test_cli_config_fifo(tmp_path):
    path = _fifo(tmp_path)
    proc = subprocess.run([sys.executable, "-m", "pwlcomp", "analyze", "--config", str(path)],
                          capture_output=True, text=True, timeout=9, stdin=subprocess.DEVNULL)
    assert proc.returncode == 2 and proc.stdout == ""
    _one_line(proc.stderr, f"pwlcomp analyze: error: argument --config: {path}: is a named "
              "pipe (FIFO), not a regular file")


@pytest.mark.parametrize("device", ["/dev/zero", "/dev/null"])
def test_cli_config_device(capsys, device):
    if not os.path.exists(device):
        pytest.skip(f"no {device}")
    status, out, err = _run(capsys, "simulate", "--config", device)
    assert status == 2 and out == ""
    _one_line(err, f"argument --config: {device}: is a device, not a regular file")


def test_cli_config_directory(capsys, tmp_path):
    status, _, err = _run(capsys, "analyze", "--config", str(tmp_path))
    assert status == 2
    _one_line(err, f"argument --config: {tmp_path}: ", "directory")


def test_cli_config_too_large(capsys, tmp_path):
    from pwlcomp.params.toml import MAX_CONFIG_BYTES

    path = tmp_path / "huge.toml"
    with open(path, "wb") as fh:  # sparse: no megabyte is written
        fh.truncate(MAX_CONFIG_BYTES + 1)
    status, out, err = _run(capsys, "analyze", "--config", str(path))
    assert status == 2 and out == ""
    _one_line(err, f"argument --config: {path}: too large: over {MAX_CONFIG_BYTES} bytes")
    path.write_bytes(b"[pi]\nKp = 0.5\n" + b"#" * (MAX_CONFIG_BYTES - 15) + b"\n")
    assert path.stat().st_size == MAX_CONFIG_BYTES
    assert load_config(path).pi.Kp == 0.5  # exactly at the limit is read


def test_cli_config_key_with_bad_kind(capsys, tmp_path):
    path = tmp_path / "c.toml"
    path.write_text("[actuator]\nkind = [1]\n", encoding="utf-8")
    status, out, err = _run(capsys, "analyze", "--config", str(path))
    assert status == 2 and out == ""
    _one_line(err, f"argument --config: {path}: actuator.kind: unknown actuator kind [1]")


def test_cli_a_real_solver_failure_exits_1(capsys, tmp_path):
    """An absurd gain makes the solver give up at once: exit 1, mode and time named."""
    path = tmp_path / "c.toml"
    path.write_text("[pi]\nKp = 1e200\n", encoding="utf-8")
    status, out, err = _run(capsys, "simulate", "--mode", "nn", "--duration", "1",
                            "--config", str(path))
    assert status == 1 and out == ""
    # the compiled BDF's words (a rate not finite: Kp e overflows), or LSODA's when
    # solve_ivp integrates; check_response's hint either way
    _one_line(err, "pwlcomp simulate: error: simulation of mode 'nn' failed at t = 0 s",
              "badly scaled")


def test_cli_internal_error_is_one_line(capsys, monkeypatch):
    def bug(*args, **kwargs):
        raise AttributeError("'NoneType' object has no attribute 'time'")

    monkeypatch.setattr(sys.modules["pwlcomp.simulation.driver"], "simulate", bug)
    status, out, err = _run(capsys, "simulate", "--duration", "1")
    assert status == 3 and out == ""
    _one_line(err, "pwlcomp simulate: error: internal error (please report it): "
              "AttributeError", "PWLCOMP_TRACEBACK=1")
    monkeypatch.setenv("PWLCOMP_TRACEBACK", "1")
    with pytest.raises(AttributeError, match="no attribute 'time'"):
        main(["simulate", "--duration", "1"])


def test_cli_out_of_memory_is_one_line(capsys, monkeypatch):
    def hungry(*args, **kwargs):
        raise MemoryError

    monkeypatch.setattr(sys.modules["pwlcomp.simulation.driver"], "simulate", hungry)
    status, _, err = _run(capsys, "simulate", "--duration", "1")
    assert status == 1
    _one_line(err, "pwlcomp simulate: error: out of memory")


# ---------------------------------------------------------------------------
# issue 20: configurations the analysis once failed on (items 9, 10, 16, 17)
# ---------------------------------------------------------------------------
ANALYZE_CONFIGS = {
    # item 16: IndexError inside control.step_info (exit 3); the figures it cannot compute
    # are null, with a note naming the values
    "B 1e7": ("[plant]\nB = 1e7\n", 0, ["python-control could not compute the step response",
                                        "plant.B = 1e+07"]),
    "viscous 1e9": ("[plant.friction]\nviscous = 1e9\n", 0,
                    ["could not compute the step response", "viscous = 1e+09"]),
    # item 17: the circle criterion's degenerate sector [2, 2] ("upper must be > lower")
    "one slope": ("[actuator]\nbreakpoints = []\nslopes = [2.0]\n", 0,
                  ["circle criterion: holds: the actuator is linear (one slope, 2)"]),
    "two equal slopes": ("[actuator]\nbreakpoints = [0.0]\nslopes = [1.0, 1.0]\n", 0,
                         ["Popov criterion: holds: the actuator is linear (one slope, 1)"]),
    # item 17: scipy's "f(a) and f(b) must have different signs" (python-control's bandwidth)
    "slope 1e-9": ("[actuator]\nbreakpoints = [0.0]\nslopes = [1e-9, 1.0]\n", 0,
                   ["could not compute the bandwidth", "slope 1e-09"]),
    "Kp Ki 1e-12": ("[pi]\nKp = 1e-12\nKi = 1e-12\n", 0,
                    ["could not compute the bandwidth", "pi.Kp = 1e-12, pi.Ki = 1e-12"]),
    # item 17: numpy's "Array must not contain infs or NaNs": refused, naming the values
    "M 1e-300": ("[plant]\nM = 1e-300\n", 2,
                 ["pwlcomp analyze: error: the PI loop with actuator slope 0.5 has a pole at "
                  "|s| = 1.1e+300 rad/s (from plant.M = 1e-300", "between 1e-100 and 1e+100"]),
    "Kp 1e308": ("[pi]\nKp = 1e308\n", 2,
                 ["pwlcomp analyze: error: the PI loop with actuator slope 0.5 has coefficients "
                  "beyond the float range (from plant.M = 0.015", "pi.Kp = 1e+308"]),
    # item 9: "the phase of G stays in [-180°, -180°], never -180°"
    "undamped": ("[plant]\nB = 0\n[pi]\nKp = 0\n", 0,
                 ["none isolated: G(jω) is real and negative at every frequency",
                  "undamped, poles 0+8.56j, 0-8.56j"]),
    # item 10: the describing function's known miss, said where it is made
    "backlash, B 0": ("[plant]\nB = 0\n[actuator]\nkind = \"Backlash\"\nwidth = 0.2\n", 0,
                      ["w = 5.528 rad/s", "caveat: the linear part passes the third harmonic "
                       "at 0.28 of the fundamental", "cycles at 4.18, -24 %"]),
}


@pytest.mark.parametrize("case", list(ANALYZE_CONFIGS), ids=list(ANALYZE_CONFIGS))
def test_cli_analyze_extreme_configs(capsys, tmp_path, case):
    text, status, needles = ANALYZE_CONFIGS[case]
    path = tmp_path / "c.toml"
    path.write_text(text, encoding="utf-8")
    got, out, err = _run(capsys, "analyze", "--config", str(path))
    assert got == status, err
    if status == 0:
        assert err == "" and "[-180.0°, -180.0°], never -180°" not in out
        for n in needles:
            assert n in out, out
    else:
        assert out == ""
        _one_line(err, *needles)


def test_analyze_json_nulls_and_caveat(capsys, tmp_path):
    import json

    path = tmp_path / "c.toml"
    path.write_text(ANALYZE_CONFIGS["B 1e7"][0], encoding="utf-8")
    status, out, _ = _run(capsys, "analyze", "--config", str(path), "--json")
    seg = json.loads(out)["segments"][0]
    assert status == 0 and seg["step"] == {} and "step response" in seg["note"]
    path.write_text(ANALYZE_CONFIGS["backlash, B 0"][0], encoding="utf-8")
    status, out, _ = _run(capsys, "analyze", "--config", str(path), "--json")
    lc = json.loads(out)["limit_cycles"]
    assert status == 0 and lc["caveat"].startswith("the linear part passes the third harmonic")
    status, out, _ = _run(capsys, "analyze", "--json")
    assert json.loads(out)["limit_cycles"]["caveat"] is None   # the paper's loop: no cycle


def test_cli_a_library_value_error_is_not_bad_input(capsys, monkeypatch):
    """Item 17: a scipy ValueError that pwlcomp did not word (it names nothing of the
    input) is an internal error, exit 3, never "bad input"."""
    from scipy.optimize import brentq

    def broken(config=None, **kwargs):
        return brentq(lambda x: 1.0, 0.0, 1.0)

    monkeypatch.setattr(sys.modules["pwlcomp.analysis.linear"], "analyze", broken)
    status, out, err = _run(capsys, "analyze")
    assert status == 3 and out == ""
    _one_line(err, "pwlcomp analyze: error: internal error (please report it): scipy raised "
              "ValueError: f(a) and f(b) must have different signs")


@pytest.mark.parametrize("argv", [["simulate", "--help"], ["analyze"],
                                  ["analyze", "--config", "{backlash}"]],
                         ids=["simulate --help", "analyze", "analyze, a caveat"])
def test_cli_on_an_ascii_terminal(tmp_path, argv):
    """Item 15: PYTHONIOENCODING=ascii gave a UnicodeEncodeError traceback for --help
    ('±') and half of analyze's table, then a codec error ('·'). Now ASCII, exit 0."""
    path = tmp_path / "bl.toml"
    path.write_text(ANALYZE_CONFIGS["backlash, B 0"][0], encoding="utf-8")
    argv = [a.replace("{backlash}", str(path)) for a in argv]
    env = dict(os.environ, PYTHONIOENCODING="ascii")
    proc = subprocess.run([sys.executable, "-m", "pwlcomp", *argv], capture_output=True,
                          timeout=60, env=env)
    assert proc.returncode == 0, proc.stderr.decode("ascii", "replace")
    out = proc.stdout.decode("ascii")  # pure ASCII, or this raises
    assert b"Traceback" not in proc.stderr and b"codec" not in proc.stderr
    if argv[0] == "analyze":
        assert "N*m" in out and "deg" in out and "Limit cycles" in out  # the whole report
    else:
        assert "square = +/-1 with period 10 s" in out


# ---------------------------------------------------------------------------
# issue 20, item 18: what the messages and the studies now say
# ---------------------------------------------------------------------------
@pytest.mark.parametrize(("cfg", "needle"), [
    (pc.PaperConfig(actuator=Backlash(0.1, time_constant=1e-9)),
     "(here: actuator.time_constant = 1e-09 s (the play's memory relaxes that fast))"),
    (pc.PaperConfig(plant=pc.PlantParams(friction=pc.Friction(coulomb=0.1,
                                                               velocity_scale=1e-9))),
     "(here: plant.friction.velocity_scale = 1e-09 rad/s (Coulomb friction a near-step "
     "tanh(w / 1e-09)))"),
], ids=["backlash time_constant", "friction velocity_scale"])
def test_step_budget_names_the_fast_scale(cfg, needle):
    """The hint was "(an exact sign, delta = 0, or an extreme gain?)" for both."""
    with pytest.raises(pc.SimulationError, match="gave up after 2000 solver steps") as info:
        _sim(config=cfg, max_steps=2000)
    assert needle in str(info.value) and "an exact sign, delta = 0" not in str(info.value)


def test_reproduce_stops_at_the_first_run_it_cannot_do_without():
    """velocity_scale = 1e-9: every run spends its step budget; reproduce took 216 s
    (69 runs) to report what one run shows in 3 s. Measured now: 4-5 s on two cores."""
    cfg = pc.PaperConfig(plant=pc.PlantParams(friction=pc.Friction(coulomb=0.1,
                                                                    velocity_scale=1e-9)))
    from pwlcomp.reproduction import reproduce

    t0 = time.perf_counter()
    with pytest.raises(pc.SimulationError, match="velocity_scale = 1e-09"):
        reproduce(cfg, duration=20.0)
    assert time.perf_counter() - t0 < 30.0


def test_blocks_backend_failing_before_its_first_step():
    """M = 1e-9 on the blocks backend: python-control's "State vector is the wrong shape"."""
    with pytest.raises(pc.SimulationError, match=r"the solver \(LSODA\) failed before its "
                       r"first step, so python-control had no response to build .*method="
                       r"'Radau' or 'BDF' may get through"):
        _sim(config=pc.PaperConfig(plant=pc.PlantParams(M=1e-9)), mode="linear",
             backend="blocks", duration=1.0)  # (0.5 s happens to get through)


def test_a_unit_slope_actuator_is_not_blamed_on_the_duration():
    """An ideal actuator's reproduce said "use a longer --duration"."""
    from pwlcomp.reproduction.claims import unmeasurable
    from pwlcomp.studies.measure import why_not_judged

    ideal = pc.PiecewiseLinear((0.0,), (1.0, 1.0))
    by = {("sine", "pwl"): {"rms_deviation": 0.0}}
    for text in (unmeasurable(by, ["sine"], ideal), why_not_judged(0.0, ideal)):
        assert "the actuator is ideal (every slope 1)" in text and "longer" not in text
    assert "use a longer --duration" in unmeasurable(by, ["sine"], PAPER)


def test_describing_function_response_inside_the_dead_zone():
    """python-control refines a crossing of -1/N = -inf (N = 0 inside the dead zone) at a
    NaN amplitude; pwlcomp's actuator raised there ("amplitude must be finite"), where
    python-control's own backlash, also N = 0 inside its play, returns NaN: now the same."""
    import control as ct

    from pwlcomp.analysis.lure import loop_transfer_function

    G = loop_transfer_function(pc.PaperConfig(), actuator_lag=(2.0, 2.0))
    amps = [0.05, 0.1, 0.12]  # inside [-0.15, 0.2] and inside the play of width 0.4
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # python-control's own divide-by-zero and refinement
        ours = ct.describing_function_response(G, DeadZone(-0.15, 0.2), amps,
                                               warn_nyquist=False)
        theirs = ct.describing_function_response(G, ct.friction_backlash_nonlinearity(0.4),
                                                 amps, warn_nyquist=False)
    assert np.isnan(np.asarray(ours.intersections, dtype=float)).all()
    assert np.isnan(np.asarray(theirs.intersections, dtype=float)).all()
    n = DeadZone(-0.15, 0.2).describing_function(np.array([0.1, NAN, 1.0]))
    assert n[0] == 0 and np.isnan(n[1]) and n[2].real > 0
    with pytest.raises(ValueError, match=r"amplitude must be > 0, got -1\.0"):
        DeadZone(-0.15, 0.2).describing_function(-1.0)   # a bad amplitude still is


def test_cli_bench_says_why_nothing_is_ranked(capsys, tmp_path):
    """An ideal actuator: bench printed "continuous:  ... (median ratio to PI alone)"."""
    path = tmp_path / "ideal.toml"
    path.write_text("[actuator]\nbreakpoints = [0.0]\nslopes = [1.0, 1.0]\n", encoding="utf-8")
    status, out, _ = _run(capsys, "bench", "--config", str(path), "--cases",
                          "configured actuator, sine", "--compensators", "PI only",
                          "--workers", "1", "--quiet", "--out", str(tmp_path / "b"))
    assert status == 0
    assert ("continuous: nothing to rank: PI alone deviates from the ideal-actuator loop by "
            "less than MIN_DEVIATION = 0.001 rad/s in every case run (for the configured "
            "loop: the actuator is ideal (every slope 1)") in out
    assert "(median ratio to PI alone)" not in out


# ---------------------------------------------------------------------------
# issue 20, item 19: the help says what the commands do
# ---------------------------------------------------------------------------
def _help(capsys, *argv):
    with pytest.raises(SystemExit) as info:
        main([*argv, "--help"])
    assert info.value.code == 0
    return capsys.readouterr().out


@pytest.mark.parametrize("sub", ["reproduce", "simulate", "analyze", "deploy", "bench"])
def test_every_config_help_names_every_table(capsys, sub):
    text = " ".join(_help(capsys, sub).split())
    for table in ("[plant]", "[plant.friction]", "[pi]", "[filter]", "[actuator]",
                  "[compensator]", "[torque_loop]", "[adaptive_inverse]", "[sampling]"):
        assert table in text, (sub, table)
    assert "130 interrupted" in text


def test_help_texts(capsys):
    deploy = " ".join(_help(capsys, "deploy").split())
    assert "%%" not in deploy and "ratio <= 1 %)" in deploy
    assert "--delay N computation delay in samples, 0 ... 100" in deploy
    bench = " ".join(_help(capsys, "bench").split())
    assert "about a minute" not in bench and "about 10 s on two cores" in bench
    simulate = " ".join(_help(capsys, "simulate").split())
    assert '{"mode", "reference", "duration", "method", "metrics"}' in simulate
    assert '"method": "discrete" for a sampled loop' in simulate
    assert "torque_loop or adaptive_inverse (the rival compensators)" in simulate
    from pwlcomp.cli._args import MAX_DELAY
    from pwlcomp.params.sampling import MAX_DELAY as PARAMS_MAX_DELAY

    assert MAX_DELAY == PARAMS_MAX_DELAY


def test_cli_delay_beyond_its_maximum(capsys, tmp_path):
    status, out, err = _run(capsys, "deploy", "--delay", "101", "--out", str(tmp_path))
    assert status == 2 and out == ""
    _one_line(err, "argument --delay: must be in 0 ... 100, got '101'")


def test_sampled_loop_takes_no_solver(capsys, tmp_path):
    """--method and rtol were ignored for a sampled loop while the JSON said "RK45"."""
    import json

    path = tmp_path / "drive.toml"
    path.write_text("[sampling]\nTs = 1e-3\n", encoding="utf-8")
    status, out, err = _run(capsys, "simulate", "--config", str(path), "--method", "RK45",
                            "--duration", "0.1", "--json")
    assert status == 2 and out == ""
    _one_line(err, f"argument --method: RK45 does not apply: the --config file {path} has a "
              "[sampling] table", "leave --method out")
    status, out, _ = _run(capsys, "reproduce", "--config", str(path), "--method", "BDF",
                          "--out", str(tmp_path / "r"))
    assert status == 2
    status, out, _ = _run(capsys, "simulate", "--config", str(path), "--duration", "0.1",
                          "--json", "--mode", "pwl")
    assert status == 0 and json.loads(out)["method"] == "discrete"
    cfg = pc.PaperConfig(sampling=pc.SamplingParams(1e-3))
    for kwargs, name in (({"method": "RK45"}, "method='RK45'"), ({"rtol": 1e-8}, "rtol=1e-08"),
                         ({"atol": 1e-9}, "atol=1e-09")):
        with pytest.raises(ValueError, match=rf"{name} does not apply to a sampled loop "
                           r"\(config\.sampling is set.*leave"):
            pc.simulate(cfg, "pwl", "sine", 0.1, **kwargs)
