"""The package's version, in one place (read by the package, the exports and the reports)."""

__all__ = ["__version__"]

__version__ = "0.1.0"
