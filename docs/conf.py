"""Sphinx configuration: the API reference from the docstrings, the examples as a gallery.

Build offline from the repository root (the ``docs`` extra):
``python -m sphinx -W -b html docs docs/_build/html``.
"""

import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
os.environ.setdefault("MPLBACKEND", "Agg")
# the examples run with their own folder as the working directory: point the data loaders
# at the repository's ../shared/data unless H2HINF_DATA says otherwise
os.environ.setdefault("H2HINF_DATA", str(ROOT.parent / "shared" / "data"))

import h2hinf  # noqa: E402

project = "h2hinf"
author = "the h2hinf developers"
copyright = "2026, the h2hinf developers (BSD-3-Clause)"
release = version = h2hinf.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    # MathJax 3 bundled into _static (sphinx-mathjax-offline, in the docs extra): the math
    # renders without a network (issue 35: 16 pages showed raw LaTeX offline)
    "sphinx-mathjax-offline",
    "numpydoc",
    "sphinx_gallery.gen_gallery",
]

# no network: no intersphinx; MathJax is served from the build's own _static
autosummary_generate = True
autodoc_default_options = {"members": True, "inherited-members": False}
autodoc_typehints = "none"
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False
default_role = "literal"

sphinx_gallery_conf = {
    "examples_dirs": str(ROOT / "examples"),
    "gallery_dirs": "auto_examples",
    "filename_pattern": r".*\.py$",          # run every example (its printed numbers are shown)
    "download_all_examples": False,
    "remove_config_comments": True,
    "abort_on_example_error": True,
    "min_reported_time": 1,
}

exclude_patterns = ["_build"]
html_theme = "furo"
html_title = f"h2hinf {release}"
