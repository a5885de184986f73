"""The reproduction of the paper: its runs, its claims checked, figures and report.

:func:`reproduce` simulates what the paper's Section 5 shows and what its
claims need (:mod:`~pwlcomp.reproduction.runs`), checks the claims
(:mod:`~pwlcomp.reproduction.claims`) and returns a :class:`Reproduction`;
:func:`write_reproduction` writes its figures
(:mod:`~pwlcomp.reproduction.figures`: ``fig6a/b``, ``fig7a/b``, ``fig8a/b``,
``fig_faults``, ``fig_beyond``), ``metrics.json`` and ``report.md``
(:mod:`~pwlcomp.reproduction.document`). Every number that decides what is run
and judged is in :mod:`~pwlcomp.reproduction.settings`.
"""

from .claims import CLAIMS, Claim, check_claims, claim_text
from .document import metrics_document, report_markdown, summary_table, write_reproduction
from .runs import Reproduction, fault_scenarios, reproduce

__all__ = ["reproduce", "Reproduction", "write_reproduction", "metrics_document",
           "report_markdown", "summary_table", "fault_scenarios", "Claim", "CLAIMS",
           "check_claims", "claim_text"]
