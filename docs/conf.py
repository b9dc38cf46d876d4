"""Sphinx configuration: the API reference (``docs/api/``) from the docstrings, and the hand-written pages.

Build it with ``python -m sphinx -b html -W --keep-going docs docs/_build/html`` (``pip install -e '.[docs]'``).
"""

from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))  # document the checkout, also when it is not installed
sys.path.insert(0, str(ROOT / "docs" / "_ext"))

project = "cpn"
author = "the cpn authors"
copyright = "the cpn authors (MIT)"

extensions = [
    "sphinx.ext.autodoc",
    "numpydoc",  # the docstrings are numpy style
    "myst_parser",  # the hand-written pages in docs/*.md
    "apiref",  # docs/_ext/apiref.py: ``.. api-module::``, a module's page from its ``__all__``
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build"]

autodoc_member_order = "bysource"
numpydoc_show_class_members = False  # autodoc lists the members; numpydoc would add a second table

# docs/ctl.md's grammar block is labelled ``ebnf``, which Pygments' EBNF lexer cannot tokenise
# (``(* ... *)`` comments after rules): it is shown as plain text, which is what it should be
suppress_warnings = ["misc.highlighting_failure"]

html_theme = "alabaster"
