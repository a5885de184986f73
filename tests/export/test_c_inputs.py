"""Bad input to the C export, and settings the package knows to be unstable.

Each case names the argument; nothing is half-written, and a directory where a
file goes is refused, never moved aside (issue: it was renamed to a hidden
``.old`` and the export exited 0).
"""

from __future__ import annotations

import dataclasses
import os
import warnings

import pytest

import pwlcomp as pc
from pwlcomp.errors import UnstableSettingsWarning
from pwlcomp.export import export_c, inner_loop_report

DESIGNED = pc.design_for_sampling(None, 1e-3)
#: the paper's delta at 1 ms: the README's "g m Ts = 29" (g = 1.45e4 1/s, m = 2)
PAPER_1MS = pc.PaperConfig(sampling=pc.SamplingParams(1e-3))


@pytest.mark.parametrize("out_dir, kind, match", [
    (None, TypeError, "out_dir must be a folder path .* got None"),
    (3, TypeError, "out_dir must be a folder path .* got 3"),
    ("", ValueError, "out_dir must name a folder, got an empty string"),
    ("  ", ValueError, "out_dir must name a folder"),
])
def test_out_dir_that_is_not_a_path(out_dir, kind, match):
    with pytest.raises(kind, match=match):
        export_c(DESIGNED, out_dir)


def test_unknown_precision_is_refused(tmp_path):
    with pytest.raises(ValueError, match="unknown precision 'half'; use one of double, float32"):
        export_c(DESIGNED, tmp_path, precision="half")
    assert list(tmp_path.iterdir()) == []


def test_a_directory_where_a_file_goes_is_refused_and_left(tmp_path):
    """Issue item 12: the directory was renamed to .pwlcomp_controller.h.*.old and the
    export reported success."""
    user = tmp_path / "pwlcomp_controller.h"
    user.mkdir()
    (user / "notes.txt").write_text("mine")
    with pytest.raises(IsADirectoryError) as info:
        export_c(DESIGNED, tmp_path)
    assert info.value.filename == str(user) and "is a directory" in str(info.value)
    assert (user / "notes.txt").read_text() == "mine"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["pwlcomp_controller.h"]


def test_out_dir_that_is_a_file_is_refused(tmp_path):
    f = tmp_path / "f"
    f.write_text("x")
    with pytest.raises(NotADirectoryError, match="out_dir is not a folder"):
        export_c(DESIGNED, f)
    assert f.read_text() == "x"


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes anywhere")
def test_unwritable_out_dir(tmp_path):  # pragma: no cover - CI runs as a user
    tmp_path.chmod(0o500)
    try:
        with pytest.raises(PermissionError):
            export_c(DESIGNED, tmp_path)
    finally:
        tmp_path.chmod(0o700)


def test_a_symlink_to_a_file_is_replaced_not_its_target(tmp_path):
    target = tmp_path / "elsewhere.h"
    target.write_text("theirs")
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "pwlcomp_controller.h").symlink_to(target)
    export_c(DESIGNED, tmp_path / "out")
    assert target.read_text() == "theirs"
    assert not (tmp_path / "out" / "pwlcomp_controller.h").is_symlink()


def test_the_paper_s_delta_at_1_ms_warns_and_still_exports(tmp_path):
    """Issue item 13: its inner loop's gain per sample is 29 times the critical value 1."""
    with pytest.warns(UnstableSettingsWarning, match=r"g m_max Ts = 29\.\d is 29\.\d times the "
                      r"critical value 1 .*pwlcomp\.design_for_sampling") as rec:
        paths = export_c(PAPER_1MS, tmp_path)
    assert len(rec) == 1 and issubclass(rec[0].category, pc.PwlcompWarning)
    assert [p.name for p in paths] == ["pwlcomp_controller.h", "pwlcomp_controller.c"]
    r = inner_loop_report(PAPER_1MS)
    # the closed form of pwlcomp.compensators.design: g = Kb + KZ1 Zb + KZ3 Zb^2 / delta, m_max = 2
    assert r["a"] == pytest.approx(14525 * 2 * 1e-3, rel=1e-3) and r["unstable"]


@pytest.mark.parametrize("cfg, mode", [
    (DESIGNED, "nn"),
    (pc.design_for_sampling(None, 1e-3, method="capped"), "nn"),   # capped by construction
    (PAPER_1MS, "torque_loop"),        # its gain is capped in a sampled loop
    (PAPER_1MS, "pwl"),
    (pc.PaperConfig(sampling=pc.SamplingParams(3e-5)), "nn"),      # a = 29 x 0.03 = 0.87
])
def test_no_warning_where_the_rule_holds(tmp_path, cfg, mode):
    with warnings.catch_warnings():
        warnings.simplefilter("error", UnstableSettingsWarning)
        export_c(cfg, tmp_path, mode=mode)


def test_the_warning_threshold_is_the_critical_gain():
    """Just below and above a* = 1 (delay 1): g m Ts = 0.9 and 1.1."""
    g = inner_loop_report(PAPER_1MS)["gain"]
    for a, unstable in ((0.9, False), (1.1, True)):
        cfg = dataclasses.replace(PAPER_1MS, sampling=pc.SamplingParams(a / (2 * g)))
        assert inner_loop_report(cfg)["unstable"] is unstable
