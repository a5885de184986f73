"""Re-execute the tutorials in place, so that their saved outputs are current.

    python tutorials/refresh.py [NAME ...]      # all of them by default

``tests/test_tutorials.py`` executes every notebook and compares the fresh
outputs with the saved ones; run this after a change that moves their numbers.
"""

from __future__ import annotations

import sys
from pathlib import Path

import nbformat
from nbclient import NotebookClient

HERE = Path(__file__).resolve().parent


def main(names: list[str]) -> None:
    paths = sorted(HERE.glob("*.ipynb")) if not names else [HERE / n for n in names]
    for path in paths:
        nb = nbformat.read(path, as_version=4)
        NotebookClient(nb, timeout=600, kernel_name="python3",
                       resources={"metadata": {"path": str(HERE)}}).execute()
        nbformat.write(nb, path)
        print(f"refreshed {path.name}")


if __name__ == "__main__":
    main(sys.argv[1:])
