"""Every tutorial notebook runs from a clean kernel, and its saved outputs are current.

Saved text outputs are compared with a fresh run number by number (relative 1e-3, so
that the last digits of a solver on another CPU do not matter) and word for word
otherwise; the count of plots must match too.
"""

from __future__ import annotations

import re
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

NOTEBOOKS = sorted((Path(__file__).resolve().parent.parent / "tutorials").glob("*.ipynb"))
_NUM = re.compile(r"[-+]?(?:\d+\.\d*|\.\d+|\d+)(?:[eE][-+]?\d+)?")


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
    saved, fresh = ("\n".join(sorted(x.splitlines())) for x in (saved, fresh))
    if _NUM.sub("#", saved) != _NUM.sub("#", fresh):
        return False
    for a, b in zip(_NUM.findall(saved), _NUM.findall(fresh), strict=True):
        x, y = float(a), float(b)
        if abs(x - y) > 1e-3 * max(abs(x), abs(y)) + 1e-9:
            return False
    return True


def test_there_are_four_tutorials():
    names = [p.name for p in NOTEBOOKS]
    assert names[:2] == ["01_pi_vs_pi_nn.ipynb", "02_linear_analysis.ipynb"]
    assert any(n.startswith("03_") for n in names)
    assert any(n.startswith("04_") for n in names)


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
