"""Every tutorial notebook runs from a clean kernel, and its saved outputs are current.

A saved number and a fresh one agree when they differ by at most one unit in their last
printed digit (``tests/_numbers.py``, the README's rule too): a value computed on another
CPU may round to the neighbouring digits, and nothing finer than the printed digits is
claimed. That holds only if every number a
notebook prints is *computed* to better than its last digit, so the notebooks print with
explicit formats and run the loops whose small deviations they print at tight tolerances
(rtol 1e-10: at simulate's default 1e-6 the nn loop's 2e-5 rad/s deviation moves by 1 % from
CPU to CPU). Integers (counts, sizes) must be equal, a saved number with more than six
significant digits (an unformatted repr) is refused, everything else is compared word for
word; the count of plots must match too.
"""

from __future__ import annotations

from pathlib import Path

import nbformat
import pytest
from _numbers import NUM as _NUM
from _numbers import same_text, significant
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "tutorials").glob("*.ipynb"))
#: more significant digits than this in a saved number: an unformatted repr
MAX_DIGITS = 6


def _texts_and_images(nb):
    texts, images = [], 0
    for cell in nb.cells:
        if cell.cell_type != "code":
            continue
        stdout = "".join(o.text for o in cell.get("outputs", [])
                         if o.output_type == "stream" and o.name == "stdout")
        if stdout:  # one string per cell: the kernel may split a stream anywhere
            texts.append(stdout)
        for out in cell.get("outputs", []):
            if out.output_type in ("execute_result", "display_data"):
                if "image/png" in out.data:
                    images += 1
                elif "text/plain" in out.data:
                    texts.append(out.data["text/plain"])
    return texts, images


def _same_text(saved: str, fresh: str) -> bool:
    # line order may differ (connection_table iterates over a set of signal names)
    return same_text(saved, fresh, sort_lines=True)


@pytest.mark.parametrize("saved, fresh, same", [
    ("dev 2.30e-05", "dev 2.31e-05", True),     # one unit: the two sides of a rounding
    ("dev 2.30e-05", "dev 2.29e-05", True),
    ("dev 2.30e-05", "dev 2.32e-05", False),    # two units: a change
    ("dev 2.33e-05", "dev 2.30e-05", False),    # 1.3 %: what rtol 1e-6 gave on two CPUs
    ("rms 0.3990", "rms 0.3991", True),
    ("rms 0.3990", "rms 0.3992", False),
    ("P = 1.3000", "P = 1.3001", True),
    ("P = 1.3000", "P = 1.4000", False),
    ("61 states", "61 states", True),
    ("61 states", "62 states", False),          # integers are counts: exact
    ("ratio 19.86 %", "ratio 19.87 %", True),
    ("ratio 19.86 %", "ratio 19.88 %", False),
    ("bounded: True", "bounded: False", False),  # words are compared as they are
    ("a 1.0e-3", "a 1.0e-03", True),
    ("x = 4.0e-04", "x = 4.1e-04", True),
    ("x = 4.0e-04", "x = 4.2e-04", False),
])
def test_same_text_allows_one_unit_in_the_last_digit(saved, fresh, same):
    assert _same_text(saved, fresh) is same


def test_there_are_four_tutorials():
    names = [p.name for p in NOTEBOOKS]
    assert names[:2] == ["01_pi_vs_pi_nn.ipynb", "02_linear_analysis.ipynb"]
    assert any(n.startswith("03_") for n in names)
    assert any(n.startswith("04_") for n in names)


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_saved_numbers_carry_only_the_digits_they_are_computed_to(path):
    texts, _ = _texts_and_images(nbformat.read(path, as_version=4))
    long = [n for t in texts for n in _NUM.findall(t) if significant(n) > MAX_DIGITS]
    assert not long, f"print these with an explicit format: {long[:5]}"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=[p.stem for p in NOTEBOOKS])
def test_notebook_runs_and_outputs_are_current(path):
    saved = nbformat.read(path, as_version=4)
    fresh = nbformat.read(path, as_version=4)
    NotebookClient(fresh, timeout=300, kernel_name="python3",
                   resources={"metadata": {"path": str(path.parent)}}).execute()
    s_texts, s_images = _texts_and_images(saved)
    f_texts, f_images = _texts_and_images(fresh)
    assert f_images >= 1 and f_images == s_images
    assert len(s_texts) == len(f_texts)
    for a, b in zip(s_texts, f_texts, strict=True):
        # reprs with memory addresses differ from run to run; keep notebooks free of them
        assert _same_text(a, b), f"saved output is stale:\n{a[:400]}\n--- now ---\n{b[:400]}"
