"""The reproduction's settings: every number that decides what is run and judged.

Each constant records why it has its value; the report and ``metrics.json``
repeat the ones a reader needs.
"""

from __future__ import annotations

from ..studies.measure import MIN_DEVIATION

__all__ = ["REFERENCES", "EDGE_SKIP", "RATIO_TARGET", "MUCH_HIGHER", "KB_FACTORS",
           "KB_SHRINK", "FAULT_TIME", "FAULT_STEP", "FAULT_WEAR", "FAULT_NOISE",
           "RECOVERY_TARGET", "GROWTH", "SCALE_RANGE", "SCALE_STEPS", "FAULT_FIGURE",
           "BEYOND_FIGURE", "MIN_DEVIATION"]

#: the references of the paper's figures, in panel order (a), (b)
REFERENCES = ("sine", "square")
#: the figure of the "beyond the paper" section
BEYOND_FIGURE = "fig_beyond.png"
#: seconds after each reference jump left out of the steady-state window
EDGE_SKIP = 0.05
#: claims (2) and (3): the compensated deviation must be at most this share
#: of the uncompensated one (the issue's "at most 5 %")
RATIO_TARGET = 0.05
#: claim (6): "much higher gain" is read as "at least this factor"
MUCH_HIGHER = 2.0
#: the K_b sweep multiplies the configured K_b by these factors
KB_FACTORS = (1.0, 10.0, 100.0, 1000.0)
#: claim (5): the largest K_b must at least halve the steady ``|T~|``
KB_SHRINK = 0.5
#: a step or wear fault starts at this fraction of the run (8 s of 20 s: mid
#: half-period of the square wave, whose edges are at 5, 10, 15 s)
FAULT_TIME = 0.4
#: the load-torque step (N·m): about a quarter of the peak T of the sine runs
FAULT_STEP = 0.3
#: actuator wear: every slope multiplied by this
FAULT_WEAR = 0.6
#: sensor noise: 1 % of the reference amplitude on w, 0.01 N·m on T, band-limited
#: (samples every 0.05 s; finer samples cost the solver a step per sample)
FAULT_NOISE = {"w_std": 0.01, "T_std": 0.01, "seed": 0, "sample_time": 0.05}
#: faults: the compensator must stay bounded and remove at least this share of
#: PI-alone's deviation (the robustness criterion of the reliability issue)
RECOVERY_TARGET = 0.8
#: a no-v2 run is "growing" when the peak ``|w - w_linear|`` of its last quarter
#: exceeds this many times that of its second quarter
GROWTH = 1.5
#: gain-scale search range and bisection steps (log-scale; 8 steps over a
#: factor 16 give the scale to about 1 %)
SCALE_RANGE = (1.0, 16.0)
SCALE_STEPS = 8
#: file name of the fault figure
FAULT_FIGURE = "fig_faults.png"
