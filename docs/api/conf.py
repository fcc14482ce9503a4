"""Sphinx configuration of the API reference (``sphinx-build -W -b html docs/api build/api``)."""
import aspifmu

project = "aspifmu"
release = aspifmu.__version__
extensions = ["sphinx.ext.autodoc", "numpydoc"]
numpydoc_show_class_members = False
autodoc_default_options = {"members": True, "undoc-members": False}
exclude_patterns = ["_build"]
html_theme = "alabaster"
