"""Issue 20, item 14: SIGINT or SIGTERM to the parent alone ends a pool's workers at once.

``timeout -s INT 14 pwlcomp bench --quick`` printed "interrupted" and never exited: the
parent waited, at the pool's shutdown, for workers that went on with their jobs (or sat
blocked on the pool's queue lock). Each case starts a real command (or a script using
``monte_carlo`` on ``local_pool``) in a subprocess, waits until its worker processes
exist, signals the parent only, and measures: the exit status, how long the parent took
to exit, and that no worker is left (read from ``/proc``: psutil is not a dependency).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

pytestmark = pytest.mark.skipif(not sys.platform.startswith("linux"),
                                reason="reads worker processes from /proc")

#: the most seconds a parent may take to exit after the signal ("a few seconds"; the
#: measured times are 0.5-1.1 s on the project's 2-core machine)
EXIT_WITHIN = 5.0

_MONTE_CARLO = textwrap.dedent("""
    import sys
    import pwlcomp as pc
    from pwlcomp.studies.pool import local_pool
    try:
        with local_pool(2) as pool:
            pc.monte_carlo(n=@n, duration=@duration, executor=pool, progress=False)
    except KeyboardInterrupt:
        sys.exit(130)
""")


def _monte_carlo(n, duration):
    return [sys.executable, "-c", _MONTE_CARLO.replace("@n", str(n)).replace(
        "@duration", repr(duration))]


def _children(pid):
    try:
        with open(f"/proc/{pid}/task/{pid}/children") as fh:
            return [int(k) for k in fh.read().split()]
    except OSError:
        return []


def _alive(pid):
    """Running (not gone, not a zombie waiting for its reaper)."""
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _interrupt(argv, sig, tmp_path, *, group=False, workers=2, after=0.5):
    """Run ``argv``, send ``sig`` once its workers run: to the parent alone, or (``group``)
    to its whole process group, as ``timeout -s INT`` and a terminal's Ctrl-C do."""
    proc = subprocess.Popen(argv, cwd=tmp_path, stdout=subprocess.DEVNULL,
                            stderr=subprocess.PIPE, text=True, start_new_session=group,
                            preexec_fn=_as_from_a_terminal)
    kids, t0 = [], time.monotonic()
    try:
        while time.monotonic() - t0 < 60 and proc.poll() is None:
            kids = _children(proc.pid)
            if len(kids) >= workers:
                break
            time.sleep(0.05)
        assert len(kids) >= workers, f"no {workers} workers within 60 s: {kids}"
        time.sleep(after)  # the workers are inside their jobs
        assert proc.poll() is None, "finished before the signal"
        if group:
            os.killpg(proc.pid, sig)
        else:
            os.kill(proc.pid, sig)
        t_sig = time.monotonic()
        try:
            _, err = proc.communicate(timeout=30)
        except subprocess.TimeoutExpired:  # the hang of the issue
            err = "(no exit within 30 s)"
        took = time.monotonic() - t_sig
        time.sleep(0.3)  # the kernel's SIGTERM on parent death (PDEATHSIG) is asynchronous
        left = [k for k in kids if _alive(k)]
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
        for k in kids:  # whatever the verdict, leave no process behind
            if _alive(k):
                os.kill(k, signal.SIGKILL)
    return proc.returncode, took, err, left, kids


CLI = [sys.executable, "-m", "pwlcomp"]


def _as_from_a_terminal():
    """The child starts with SIGINT at its default, as a command typed at a terminal does,
    whatever this test run inherited: a pytest started as a background job of a script
    (``pytest &`` without job control, ``nohup``) has SIGINT ignored, its children keep it
    ignored across exec, Python then installs no KeyboardInterrupt handler, and the
    command rightly goes on (a CI run saw exit 0 for 130 that way)."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _ignoring_sigint():
    """The child starts with SIGINT ignored, as a background job of a script does."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


@pytest.mark.parametrize("argv, sig, group, status", [
    (CLI + ["bench", "--quick", "--out", "b", "--quiet"], signal.SIGINT, False, 130),
    (CLI + ["reproduce", "--out", "r", "--quiet"], signal.SIGTERM, False, 130),
    # the issue's `timeout -s INT 14 pwlcomp bench --quick`: the signal reaches the
    # workers too, and one waiting for a job dies holding the pool's queue lock: the other
    # blocked on it and the parent waited for ever (here: one draw, so one worker idles)
    (_monte_carlo(1, 3000.0), signal.SIGINT, True, 130),
    # the API without a SIGTERM handler: the parent dies at once, its workers follow
    (_monte_carlo(400, 20.0), signal.SIGTERM, False, -signal.SIGTERM),
], ids=["bench SIGINT", "reproduce SIGTERM", "monte_carlo SIGINT to the group",
        "monte_carlo SIGTERM"])
def test_signal_to_the_parent_ends_the_workers(tmp_path, argv, sig, group, status):
    got, took, err, left, kids = _interrupt(argv, sig, tmp_path, group=group)
    assert got == status, err[-2000:]
    assert took < EXIT_WITHIN, (took, err[-2000:])
    assert left == [], f"workers {left} of {kids} still running"
    if argv[:3] == CLI:
        assert err.strip().splitlines()[-1].endswith("error: interrupted")


@pytest.fixture(scope="module")
def sampled_loop_compiled():
    """The sampled loop in numba's disk cache before a deploy is signalled (a no-op load
    where it is, as after ``pip install .``). On a cold cache (an editable install's first
    run, a new numba) the signal lands inside the compilation, where numba swallows the
    KeyboardInterrupt in a ctypes callback ("Exception ignored on calling ctypes callback
    function"); deploy then stops, 130, only when the compilation ends, 10 to 20 s later
    (measured once in five here), which is no hang but not what these tests time."""
    from pwlcomp.simulation.fused.sampled import warm_up_sampled

    warm_up_sampled()


@pytest.mark.usefixtures("sampled_loop_compiled")
@pytest.mark.parametrize("workers", ["1", "2"])
def test_deploy_sigterm_exits_130(tmp_path, workers):
    """deploy: SIGTERM is Ctrl-C there too, exit 130 (it died with the signal's own
    status, -15, and no word), and its pool's workers are ended. An interrupt that lands
    inside the compiled sampled loop (``--workers 1``: the runs in this process) is
    wrapped by numba in a SystemError: still 130, not an internal error."""
    # --duration 90 (at most MAX_SAMPLES at 0.1 ms): a study of 5 to 10 s, which the signal
    # lands inside
    proc = subprocess.Popen(CLI + ["deploy", "--out", "d", "--quiet", "--duration", "90",
                                   "--workers", workers], cwd=tmp_path,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_as_from_a_terminal)
    time.sleep(3.0)  # imported (about 2 s) and simulating
    assert proc.poll() is None
    proc.send_signal(signal.SIGTERM)
    t0 = time.monotonic()
    _, err = proc.communicate(timeout=30)
    assert proc.returncode == 130 and time.monotonic() - t0 < EXIT_WITHIN, err
    assert err.strip().splitlines()[-1] == "pwlcomp deploy: error: interrupted"
    assert not (tmp_path / "d" / "deploy.json").exists()


@pytest.mark.usefixtures("sampled_loop_compiled")
def test_a_command_started_ignoring_sigint_keeps_ignoring_it(tmp_path):
    """``pwlcomp deploy &`` in a script: the shell starts it with SIGINT ignored so that the
    terminal's Ctrl-C is not its to take. The command line used to install its handler
    over that (so a Ctrl-C meant for the script's foreground job ended it); now it leaves
    an ignored SIGINT ignored, as Python itself does, and SIGTERM still ends it with 130."""
    proc = subprocess.Popen(CLI + ["deploy", "--out", "d", "--quiet", "--duration", "90",
                                   "--workers", "1"], cwd=tmp_path,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                            preexec_fn=_ignoring_sigint)
    try:
        time.sleep(3.0)  # imported (about 2 s) and simulating
        assert proc.poll() is None, "finished before the signal"
        proc.send_signal(signal.SIGINT)
        time.sleep(1.0)  # an interrupt would have ended it within 0.5 s (EXIT_WITHIN's note)
        assert proc.poll() is None, "the ignored SIGINT ended it"
        proc.send_signal(signal.SIGTERM)
        _, err = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.communicate()
    assert proc.returncode == 130, err
    assert err.strip().splitlines()[-1] == "pwlcomp deploy: error: interrupted"
    assert not (tmp_path / "d" / "deploy.json").exists()


def test_a_swallowed_interrupt_stops_the_jobs_at_the_next_one():
    """A KeyboardInterrupt raised inside a C callback (numba loading compiled code calls back
    through ctypes) is printed as "ignored" and lost; the CI saw deploy then finish and exit 0
    after SIGTERM. The handler's flag (pwlcomp._stop) is checked before each job."""
    from pwlcomp import _stop
    from pwlcomp.studies.pool import map_jobs

    ran = []

    def job(i):
        ran.append(i)
        if i == 1:
            _stop.request()  # as the handler does, its raise swallowed
        return i

    _stop.clear()
    try:
        with pytest.raises(KeyboardInterrupt):
            map_jobs(job, range(5))
    finally:
        _stop.clear()
    assert ran == [0, 1]


def test_a_swallowed_interrupt_stops_a_pool_without_waiting_for_a_job():
    """On a pool the flag is looked at every POLL seconds, not only when a job ends: a
    SIGTERM whose KeyboardInterrupt was lost in an at-fork handler (logging's, while the
    pool forked its workers; a CI run) took 6.6 s to act, the time its next job took."""
    import threading

    from pwlcomp import _stop
    from pwlcomp.studies.pool import local_pool, map_jobs

    _stop.clear()
    pool = local_pool(2)
    try:
        timer = threading.Timer(0.3, _stop.request)  # as the handler does, its raise lost
        t0 = time.monotonic()
        timer.start()
        with pytest.raises(KeyboardInterrupt):
            map_jobs(time.sleep, [30.0], executor=pool)  # one job of 30 s
        took = time.monotonic() - t0
    finally:
        _stop.clear()
        pool.shutdown(wait=False, cancel_futures=True)
    assert took < 5.0, took  # POLL (0.2 s) after the request, and the workers ended


def test_a_swallowed_interrupt_writes_nothing_and_exits_130(tmp_path, monkeypatch, capsys):
    from pwlcomp import _stop
    from pwlcomp.cli import main
    from pwlcomp.studies import deploy

    real = deploy.deploy_study

    def study(*args, **kwargs):
        out = real(*args, **kwargs)
        _stop.request()  # the signal arrived, its KeyboardInterrupt lost in a callback
        return out

    monkeypatch.setattr(deploy, "deploy_study", study)
    status = main(["deploy", "--Ts", "5e-3", "--duration", "1", "--workers", "1", "--quiet",
                   "--out", str(tmp_path / "d")])
    assert status == 130 and not (tmp_path / "d" / "deploy.json").exists()
    assert capsys.readouterr().err.strip().splitlines()[-1] == "pwlcomp deploy: error: interrupted"
    assert not _stop.requested()  # cleared for the next command in this process
