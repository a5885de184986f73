"""sweep() and monte_carlo(): same results on every executor, valid draws."""

from __future__ import annotations

import dataclasses
import math
import sys
import threading
from concurrent.futures import Executor, Future, ProcessPoolExecutor

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import pwlcomp as pc
from pwlcomp import PaperConfig
from pwlcomp.nonlinearity import Backlash, DeadZone, PiecewiseLinear, Saturation
from pwlcomp.params.compensators import TorqueLoopParams
from pwlcomp.studies import sweeps as sweeps
from pwlcomp.studies.sweeps import draw_configs, monte_carlo, run_config, summarize, sweep

DURATION = 1.5  # short: the claims here are about plumbing, not about the paper


def _grid():
    cfg = pc.PaperConfig()
    return [dataclasses.replace(cfg, pi=dataclasses.replace(cfg.pi, Kp=kp))
            for kp in (0.2, 0.3, 0.5)]


@pytest.fixture(scope="module")
def serial():
    return sweep(_grid(), mode="nn", duration=DURATION, progress=False)


def test_serial_result_is_metrics_against_own_linear_loop(serial):
    cfg = _grid()[2]
    lin = pc.simulate(cfg, "linear", "sine", DURATION)
    assert serial[2] == pc.metrics(pc.simulate(cfg, "nn", "sine", DURATION), lin)
    assert len(serial) == 3 and len({r["rms_error"] for r in serial}) == 3


def test_process_pool_equals_serial(serial):
    with ProcessPoolExecutor(max_workers=2) as ex:
        assert sweep(_grid(), mode="nn", duration=DURATION, executor=ex,
                     progress=False) == serial


def _blas_threads(_job):
    from threadpoolctl import threadpool_info

    return sorted({(i["internal_api"], i["num_threads"]) for i in threadpool_info()
                   if i["user_api"] == "blas"})


def test_local_pool_workers_run_blas_on_one_thread():
    """local_pool's workers cap BLAS at one thread (the pool is the parallelism); this
    process keeps its own (OpenBLAS's default is a thread per core: 2 on the 2-core CI)."""
    from pwlcomp.studies.pool import local_pool, map_jobs

    here = _blas_threads(None)
    assert here, "no BLAS library found: nothing to check"
    with local_pool(2) as pool:
        seen = map_jobs(_blas_threads, range(4), executor=pool)
    assert all(s == [(api, 1) for api, _ in here] for s in seen), (here, seen)
    assert _blas_threads(None) == here


def test_dask_local_cluster_equals_serial(serial):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            got = sweep(_grid(), mode="nn", duration=DURATION,
                        executor=client.get_executor(), progress=False)
    assert got == serial


class _ReversedExecutor(Executor):
    """Finishes the first task submitted last: results must still come back in order."""

    def __init__(self):
        self.timers = []

    def submit(self, fn, /, *args, **kwargs):
        fut = Future()
        value = fn(*args, **kwargs)
        timer = threading.Timer(0.3 / (len(self.timers) + 1), fut.set_result, (value,))
        self.timers.append(timer)
        timer.start()
        return fut


def test_order_kept_when_completion_order_differs(serial):
    assert sweep(_grid(), mode="nn", duration=DURATION, executor=_ReversedExecutor(),
                 progress=False) == serial


def test_progress_bar_and_its_absence(serial, monkeypatch, capsys):
    pytest.importorskip("tqdm")
    grid = _grid()[:1]
    assert sweep(grid, mode="nn", duration=DURATION, progress=True) == serial[:1]
    assert "1/1" in capsys.readouterr().err
    monkeypatch.setitem(sys.modules, "tqdm.auto", None)  # tqdm not installed
    assert sweep(grid, mode="nn", duration=DURATION, progress=True) == serial[:1]
    assert capsys.readouterr().err == ""


def _lost(t):
    if t > 0.5:
        raise ValueError("sensor lost")
    return 0.0


def test_errors_raise_or_record():
    cfg = [pc.PaperConfig()]
    with pytest.raises(pc.SimulationError, match="sensor lost"):
        sweep(cfg, mode="pwl", reference=_lost, duration=1.0, progress=False)
    (row,) = sweep(cfg, mode="pwl", reference=_lost, duration=1.0, progress=False,
                   errors="record")
    assert math.isnan(row["rms_deviation"]) and "sensor lost" in row["error"]


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        ({"configs": [pc.PaperConfig(), "paper"]}, TypeError,
         r"configs\[1\] must be a PaperConfig"),
        ({"mode": "ideal"}, ValueError, "unknown mode 'ideal'"),
        ({"duration": 0.0}, ValueError, "duration must be > 0"),
        ({"errors": "ignore"}, ValueError, "errors must be 'raise' or 'record'"),
        ({"executor": object()}, TypeError, "executor must be a concurrent.futures.Executor"),
        ({"rtol": 1e-3, "mode": "pwl", "reference": "sine", "config": None}, TypeError,
         "'config' is set per run by the sweep"),
        ({"states": True}, TypeError, "'states' is set per run by the sweep"),
    ],
)
def test_sweep_bad_input(kwargs, exc, match):
    args = {"configs": [pc.PaperConfig()], "mode": "pwl", "duration": 1.0, "progress": False}
    args.update(kwargs)
    with pytest.raises(exc, match=match):
        sweep(**args)


def test_run_config_is_the_worker():
    out = run_config(pc.PaperConfig(), ("pwl", "inverse"), "square", 6.0, {})
    assert set(out) == {"pwl", "inverse"}
    assert out["inverse"]["rms_deviation"] < out["pwl"]["rms_deviation"]


# -- Monte Carlo --------------------------------------------------------------
def test_monte_carlo_summary_and_reproducibility():
    table, summary = monte_carlo(n=3, duration=DURATION, seed=7, progress=False)
    assert len(table) == 3 and [r["index"] for r in table] == [0, 1, 2]
    assert set(summary) == {"n", "n_bounded", "fraction_bounded", "median_ratio",
                            "p95_ratio"}
    assert summary["n"] == 3 and 0.0 <= summary["fraction_bounded"] <= 1.0
    assert summary == summarize(table)
    for row in table:
        assert row["ratio"] == pytest.approx(row["nn_rms_deviation"]
                                             / row["pwl_rms_deviation"])
        assert row["bounded"] == (row["error"] is None and row["nn_max_deviation"] <= 1.0)
    again, summary2 = monte_carlo(n=3, duration=DURATION, seed=7, progress=False)
    assert again == table and summary2 == summary
    other, _ = monte_carlo(n=3, duration=DURATION, seed=8, progress=False)
    assert [r["M"] for r in other] != [r["M"] for r in table]


def test_summarize_counts_unbounded_runs():
    rows = [{"ratio": 0.1, "bounded": True}, {"ratio": 0.3, "bounded": True},
            {"ratio": math.nan, "bounded": False}, {"ratio": 50.0, "bounded": False}]
    s = summarize(rows)
    assert s["n"] == 4 and s["n_bounded"] == 2 and s["fraction_bounded"] == 0.5
    assert s["median_ratio"] == pytest.approx(0.2)
    assert s["p95_ratio"] == pytest.approx(0.1 + 0.95 * 0.2)
    assert math.isnan(summarize([{"ratio": 1.0, "bounded": False}])["median_ratio"])


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 2**31), s_b=st.floats(0.0, 0.99), s_s=st.floats(0.0, 0.99))
def test_draws_are_valid_actuators(seed, s_b, s_s):
    cfg = pc.PaperConfig()  # breakpoints (-0.6, 0, 0.7)
    for c in draw_configs(cfg, 5, spread_slopes=s_s, spread_breakpoints=s_b, seed=seed):
        b, s = c.actuator.breakpoints, c.actuator.slopes
        assert all(m > 0 for m in s)  # PiecewiseLinear validated them, and so do we
        assert b[0] < 0 and b[1] == 0.0 and b[2] > 0 and np.all(np.diff(b) > 0)
        assert c.plant.M > 0 and c.plant.B >= 0
        assert c.pi == cfg.pi and c.compensator == cfg.compensator


def test_draws_within_spread_and_order_kept_by_redrawing():
    act = PiecewiseLinear((0.1, 0.12, 0.5), (1.0, 2.0, 1.5, 0.7))
    cfg = dataclasses.replace(pc.PaperConfig(), actuator=act)
    draws = draw_configs(cfg, 50, spread_M=0.1, spread_breakpoints=0.3, seed=3)
    for c in draws:
        assert abs(c.plant.M / cfg.plant.M - 1) <= 0.1
        ratios = np.array(c.actuator.breakpoints) / np.array(act.breakpoints)
        assert np.all(np.abs(ratios - 1) <= 0.3) and np.all(np.diff(c.actuator.breakpoints) > 0)
    assert draws == draw_configs(cfg, 50, spread_M=0.1, spread_breakpoints=0.3, seed=3)


@pytest.mark.parametrize("actuator", [DeadZone(-0.15, 0.2), Saturation(-0.5, 0.5),
                                      Backlash(0.1, initial_output=0.05)])
def test_draws_for_other_actuator_kinds(actuator):
    cfg = dataclasses.replace(pc.PaperConfig(), actuator=actuator)
    draws = draw_configs(cfg, 20, spread_slopes=0.5, spread_breakpoints=0.5, seed=1)
    assert {type(c.actuator) for c in draws} == {type(actuator)}
    assert len({c.actuator for c in draws}) == 20


@pytest.mark.parametrize(
    "kwargs, exc, match",
    [
        ({"spread_M": 1.0}, ValueError, r"spread_M must be < 1"),
        ({"spread_slopes": -0.1}, ValueError, "spread_slopes must be >= 0"),
        ({"n": 0}, ValueError, "n must be >= 1"),
        ({"seed": 1.5}, TypeError, "seed must be an integer"),
        ({"config": "paper"}, TypeError, "config must be a PaperConfig"),
    ],
)
def test_draw_bad_input(kwargs, exc, match):
    with pytest.raises(exc, match=match):
        draw_configs(**kwargs)


def test_breakpoints_too_wide_to_keep_order():
    """Ten breakpoints 0.1 % apart under a 50 % spread: ordered in 1 draw of 10!."""
    act = PiecewiseLinear(tuple(0.1 * (1 + 1e-3 * k) for k in range(10)), (1.0,) * 11)
    cfg = dataclasses.replace(pc.PaperConfig(), actuator=act)
    with pytest.raises(ValueError, match="spread_breakpoints = 0.5 is too wide"):
        draw_configs(cfg, 1, spread_breakpoints=0.5, seed=0)


def test_monte_carlo_bad_bound():
    with pytest.raises(ValueError, match="bound must be > 0"):
        monte_carlo(n=1, bound=0.0, progress=False)


@pytest.mark.parametrize(
    "configs, match",
    [(5, "configs must be a sequence of PaperConfig, got 5"),
     (PaperConfig(), "configs must be a sequence of PaperConfig"),
     ([PaperConfig(), "paper"], r"configs\[1\] must be a PaperConfig, got 'paper'")],
)
def test_sweep_refuses_bad_configs(configs, match):
    with pytest.raises(TypeError, match=match):
        sweep(configs, mode="nn", duration=1.0, progress=False)


def test_sweep_progress_must_be_bool():
    with pytest.raises(TypeError, match="progress must be True or False"):
        sweep([PaperConfig()], mode="nn", duration=1.0, progress="yes")


def test_monte_carlo_of_a_rival_mode():
    table, summary = monte_carlo(n=2, duration=2.0, progress=False, mode="torque_loop")
    assert "torque_loop_rms_deviation" in table[0] and "nn_rms_deviation" not in table[0]
    assert summary["n_bounded"] == 2 and summary["median_ratio"] < 0.05
    with pytest.raises(ValueError, match="unknown mode 'pid'"):
        monte_carlo(n=1, duration=1.0, progress=False, mode="pid")


def test_linear_loop_ignores_the_compensator_and_rivals():
    """What lets a sweep share one linear run among configs that differ only there."""
    base = pc.PaperConfig()
    other = dataclasses.replace(
        base, compensator=dataclasses.replace(base.compensator, Kb=40.0, use_robust=False),
        torque_loop=TorqueLoopParams(bandwidth_factor=5.0))
    assert sweeps._linear_loop_key(base) == sweeps._linear_loop_key(other)
    for cfg_a, cfg_b in ((base, other), (
            dataclasses.replace(base, sampling=pc.SamplingParams(1e-3)),
            dataclasses.replace(other, sampling=pc.SamplingParams(1e-3)))):
        a = pc.simulate(cfg_a, "linear", "square", 6.0)
        b = pc.simulate(cfg_b, "linear", "square", 6.0)
        np.testing.assert_array_equal(a.states, b.states)


def test_sweep_shares_the_linear_run(monkeypatch):
    """A K_b sweep simulates its linear loop once, and gives the same numbers."""
    base = pc.PaperConfig()
    grid = [dataclasses.replace(base, compensator=dataclasses.replace(base.compensator, Kb=k))
            for k in (0.4, 4.0, 40.0)]
    seen = []
    real = sweeps.simulate

    def spy(config, mode, *args, **kwargs):
        seen.append(mode)
        return real(config, mode, *args, **kwargs)

    monkeypatch.setattr(sweeps, "simulate", spy)
    out = pc.sweep(grid, duration=2.0, progress=False)
    assert seen.count("linear") == 1 and seen.count("nn") == 3
    alone = [run_config(c, ("nn",), "sine", 2.0, {})["nn"] for c in grid]
    assert out == alone
