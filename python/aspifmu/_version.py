"""The package version, written once: pyproject.toml reads it (``[tool.setuptools.dynamic]``),
``aspifmu.__version__`` and ``aspifmu --version`` show it, the FMU build stamps it."""

__all__ = ["__version__"]

__version__ = "0.2.0"
