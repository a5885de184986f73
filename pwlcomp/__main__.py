"""``python -m pwlcomp`` is the ``pwlcomp`` command."""

from .cli import main

if __name__ == "__main__":  # pragma: no cover
    raise SystemExit(main())
