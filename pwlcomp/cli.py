"""Command-line front end (placeholder until the reproduce/simulate/analyze CLI lands)."""

from __future__ import annotations

import sys

from .loop import MODES
from .simulate import metrics, simulate


def main(argv=None) -> int:
    """Simulate the paper's four modes on both references and print their metrics."""
    print(f"{'reference':9s} {'mode':8s} {'rms_error':>10s} {'rms_dev':>10s}")
    for ref in ("sine", "square"):
        base = simulate(mode="linear", reference=ref)
        for mode in MODES:
            m = metrics(simulate(mode=mode, reference=ref), base)
            print(f"{ref:9s} {mode:8s} {m['rms_error']:10.5f} {m['rms_deviation']:10.2e}")
    return 0


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
