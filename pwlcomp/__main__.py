"""``python -m pwlcomp`` is the ``pwlcomp`` command."""

from .cli import run

if __name__ == "__main__":  # pragma: no cover
    run()
