"""The NN compensator's right-hand side against the paper's equations.

Closed-loop tracking alone cannot validate the tuning law: with the paper's
gains the robustifying term v2 does most of the compensation. So the block's
derivatives are compared, at random states, with an independent scalar
transcription of Eqs. (24), (27), (32) and (33).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import pwlcomp as pc


def equations(x, e, wd, Tdes, dTdes, T, p: pc.CompensatorParams):
    """Eqs. (24), (27), (32), (33) written out element by element."""
    L = p.hidden
    V = [[x[1 + i * L + j] for j in range(L)] for i in range(6)]
    W = [x[1 + 6 * L + k] for k in range(L + 1)]
    Tt = Tdes - T
    Zn = math.sqrt(sum(v * v for row in V for v in row) + sum(w * w for w in W))
    xnn = [1.0, e, wd, Tt, T, Zn]
    h = [math.tanh(sum(V[i][j] * xnn[i] for i in range(6))) for j in range(L)]
    sig = [1.0] + h
    sgn = math.tanh(Tt / p.delta) if p.delta > 0 else float(np.sign(Tt))
    v2 = (-p.KZ1 * (Zn + p.ZM) * (Tt + abs(e) * sgn) - p.KZ2 * abs(e) * sgn
          - p.KZ3 * (Zn + p.ZM) ** 2 * sgn) if p.use_robust else 0.0
    nn = sum(W[k] * sig[k] for k in range(L + 1)) if p.use_nn else 0.0
    out = [p.Kb * Tt + dTdes - nn - v2]
    learn = 1.0 if p.use_nn else 0.0  # without the NN the weights are frozen (documented)
    out += [learn * (-p.Q * abs(Tt) * xnn[i] * h[j] - p.k * p.Q * abs(Tt) * V[i][j])
            for i in range(6) for j in range(L)]
    out += [learn * (-p.S * sig[k] * Tt - p.k * p.S * abs(Tt) * W[k]) for k in range(L + 1)]
    return np.array(out)


PARAMS = [
    pc.CompensatorParams(),
    pc.CompensatorParams(hidden=3, S=2.0, Q=0.5, k=0.1, Kb=2.0, KZ1=1.0, KZ2=0.5, KZ3=0.3,
                         ZM=4.0, delta=0.2),
    pc.CompensatorParams(delta=0.0),
    pc.CompensatorParams(use_robust=False),
    pc.CompensatorParams(use_nn=False),
]


@pytest.mark.parametrize("p", PARAMS, ids=["paper", "other", "exact-sign", "no-v2", "no-nn"])
def test_rhs_matches_equations(p):
    rng = np.random.default_rng(12345)
    sys = pc.nn_compensator(p)
    n = 1 + 6 * p.hidden + p.hidden + 1
    assert sys.nstates == n
    for _ in range(20):
        x = rng.normal(size=n)
        e, wd, Tdes, dTdes, T = rng.normal(size=5)
        got = sys.dynamics(0.0, x, [e, wd, Tdes, dTdes, T])
        np.testing.assert_allclose(got, equations(x, e, wd, Tdes, dTdes, T, p),
                                   rtol=1e-12, atol=1e-12)
        assert sys.output(0.0, x, [e, wd, Tdes, dTdes, T])[0] == x[0]


def test_names_and_initial_state():
    p = pc.CompensatorParams(hidden=8, seed=7)
    sys = pc.nn_compensator(p)
    assert sys.input_labels == ["e", "w_d", "T_des", "dT_des", "T"]
    assert sys.output_labels == ["u"]
    names = sys.state_labels
    assert names[0] == "u_hat" and names[1] == "V[0,0]" and names[8] == "V[0,7]"
    assert names[48] == "V[5,7]" and names[49] == "W[0]" and names[-1] == "W[8]"
    x0 = sys.x0
    V0 = x0[1:49]
    assert x0[0] == 0.0 and np.all(x0[49:] == 0.0)
    assert np.all(np.abs(V0) <= 1.0) and np.std(V0) > 0.3  # U[-1,1] has std 0.577
    # the seed decides V0; the same seed, the same V0
    np.testing.assert_array_equal(V0, pc.nn_initial_state(p)[1:49])
    other = pc.nn_initial_state(dataclasses.replace(p, seed=8))[1:49]
    assert not np.array_equal(V0, other)


def test_closed_loop_wiring_feeds_the_equations():
    """Inside the nn loop the compensator sees e, w_d, T_des, dT_des and T = P(u_hat)."""
    cfg = pc.PaperConfig()
    loop = pc.closed_loop(cfg, "nn")
    rng = np.random.default_rng(3)
    x = loop.x0 + rng.normal(scale=0.3, size=loop.nstates)
    wd = 0.4
    w, xi, z, uh = x[0], x[1], x[2], x[3]
    e = wd - w
    Tdes = cfg.pi.Kp * e + cfg.pi.Ki * xi
    dTdes = cfg.filter.gain * (Tdes - cfg.filter.pole * z)
    T = cfg.actuator(uh)
    dx = loop.dynamics(0.0, x, [wd])
    assert loop.state_labels[:4] == ["plant_w", "pi_xi", "filter_z", "nn_u_hat"]
    np.testing.assert_allclose(dx[3:], equations(x[3:], e, wd, Tdes, dTdes, T,
                                                  cfg.compensator), rtol=1e-12, atol=1e-12)
    assert dx[0] == pytest.approx((T - cfg.plant.B * w) / cfg.plant.M)
    assert dx[1] == pytest.approx(e)
    assert dx[2] == pytest.approx(Tdes - cfg.filter.pole * z)


def test_anti_windup_demands_only_the_reachable_output():
    """With an output range, T̃ = clip(T_des, lo, hi) - T everywhere in the equations."""
    p = pc.CompensatorParams()
    sys = pc.nn_compensator(p, T_range=(-0.5, 0.5))
    rng = np.random.default_rng(5)
    x = rng.normal(size=sys.nstates)
    for Tdes, T in ((0.9, 0.5), (-2.0, -0.3), (0.2, 0.1)):
        got = sys.dynamics(0.0, x, [0.1, 0.3, Tdes, 0.01, T])
        clipped = min(max(Tdes, -0.5), 0.5)
        np.testing.assert_allclose(got, equations(x, 0.1, 0.3, clipped, 0.01, T, p),
                                   rtol=1e-12, atol=1e-12)
    # switched off, the unreachable demand is used as the paper writes it
    off = pc.nn_compensator(dataclasses.replace(p, anti_windup=False), T_range=(-0.5, 0.5))
    np.testing.assert_allclose(off.dynamics(0.0, x, [0.1, 0.3, 0.9, 0.01, 0.5]),
                               equations(x, 0.1, 0.3, 0.9, 0.01, 0.5, p), rtol=1e-12)
