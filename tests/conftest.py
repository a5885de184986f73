"""Shared fixtures: the paper's runs are simulated once per session."""

from __future__ import annotations

import functools

import matplotlib
import pytest

matplotlib.use("Agg")

import pwlcomp as pc  # noqa: E402


@functools.lru_cache(maxsize=None)
def _paper_run(mode: str, reference: str, duration: float = 20.0):
    return pc.simulate(pc.PaperConfig(), mode, reference, duration)


@pytest.fixture(scope="session")
def paper_run():
    """``paper_run(mode, reference)``: a cached 20 s run with the paper's config."""
    return _paper_run
