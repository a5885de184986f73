"""References: a user's subclass is the same signal on both backends.

A subclass of :class:`pwlcomp.Sine` / :class:`pwlcomp.Square` that overrides
``__call__`` has no compiled kernel (``kernel is None``), so the fused backend
evaluates it in Python like the block diagram does; one that does not
override it keeps the compiled kernel. Malformed kernels are bad input
(test_bad_input.py).
"""

from __future__ import annotations

import numpy as np
import pytest

import pwlcomp as pc
from pwlcomp.signals.references import compiled_kernel

#: fused and blocks integrate the same equations at rtol 1e-6; measured max
#: |Δ| of every output on these runs: 1.2e-6
TOL = 1e-5


class OffsetSine(pc.Sine):
    """sin t + 0.5: calls the parent and shifts it."""

    def __call__(self, t):
        v, d = super().__call__(t)
        return v + 0.5, d


class FlippedSquare(pc.Square):
    """The square wave starting at -1 (the parent's jumps are kept)."""

    def __call__(self, t):
        v, d = super().__call__(t)
        return -v, d


class PlainSine(pc.Sine):
    """A subclass that changes nothing: still compiled."""


@pytest.mark.parametrize("ref, first", [(OffsetSine(), 0.5), (FlippedSquare(), -1.0)],
                         ids=["OffsetSine", "FlippedSquare"])
def test_subclass_overriding_call_is_the_same_signal_on_both_backends(ref, first):
    assert compiled_kernel(ref) is None  # evaluated in Python on both backends
    runs = {b: pc.simulate(mode="nn", reference=ref, duration=1.0, backend=b)
            for b in ("fused", "blocks")}
    for r in runs.values():
        assert r.outputs["w_d"][0] == first
        np.testing.assert_allclose(r.outputs["w_d"], [ref(t)[0] for t in r.time], atol=1e-15)
    for name in pc.LOOP_OUTPUTS:
        assert np.max(np.abs(runs["fused"].outputs[name] - runs["blocks"].outputs[name])) \
            <= TOL, name


def test_subclass_not_overriding_call_keeps_the_kernel():
    assert compiled_kernel(PlainSine(2.0, 3.0)) == (0, (2.0, 3.0))
    assert PlainSine(2.0, 3.0)(0.1) == pc.Sine(2.0, 3.0)(0.1)
