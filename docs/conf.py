"""Sphinx configuration of the chassisopt documentation.

Build it with ``python -m sphinx -W --keep-going -b html docs build/docs/html``
(``.ci/run`` does, after the tests); the executed gallery needs the package
importable and a C compiler for the FMU example.
"""

from __future__ import annotations

import sys
from pathlib import Path

DOCS = Path(__file__).resolve().parent
ROOT = DOCS.parent
sys.path.insert(0, str(ROOT / "src"))
sys.path.insert(0, str(DOCS / "_ext"))

from chassisopt import __version__  # noqa: E402  (after the source folder is on the path)

project = "chassisopt"
author = "the chassisopt authors"
copyright = "the chassisopt authors, Apache-2.0"
version = release = __version__

extensions = [
    "myst_parser",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "sphinx_gallery.gen_gallery",
    "apipages",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "auto_examples/*.ipynb", "auto_examples/*.py", "auto_examples/*.zip",
                    "auto_examples/*.md5", "auto_examples/*.pickle", "auto_examples/*.json"]

# ---------------------------------------------------------------- Markdown (MyST)
myst_enable_extensions = ["dollarmath", "amsmath", "colon_fence", "deflist", "html_image"]
myst_heading_anchors = 4
# the physics page's numbered sections carry stable HTML anchors (<a id="s2-7">) that links use
myst_url_schemes = ["http", "https", "mailto"]
# Docstrings name related objects relative to their module (``equations.RoadTable``); where two
# models have a module of that name Sphinx warns that it found more than one target and links the
# nearest. Broken references (a missing page, label or file) still fail the build.
suppress_warnings = ["myst.header", "ref.python"]

# ---------------------------------------------------------------- API reference
autosummary_generate = False  # the pages come from _ext/apipages.py
autosummary_imported_members = False
autodoc_default_options = {"members": True, "show-inheritance": True}
autodoc_typehints = "none"           # numpydoc's type lines carry the shapes and units
autodoc_member_order = "bysource"
numpydoc_show_class_members = False  # autodoc lists the members once
numpydoc_class_members_toctree = False
numpydoc_validation_checks: set[str] = set()

# ---------------------------------------------------------------- gallery
sphinx_gallery_conf = {
    "examples_dirs": [str(ROOT / "examples" / "gallery")],
    "gallery_dirs": ["auto_examples"],
    "filename_pattern": r"/plot_",
    "download_all_examples": False,
    "remove_config_comments": True,
    "within_subsection_order": "FileNameSortKey",
    "abort_on_example_error": False,
    "only_warn_on_example_error": False,
    "matplotlib_animations": False,
    "image_scrapers": ("matplotlib", "gallery_scraper.figures"),  # a name, so the config stays cacheable
    "reset_modules": ("matplotlib",),
    "show_memory": False,
    "plot_gallery": "True",
}

# ---------------------------------------------------------------- HTML
html_theme = "pydata_sphinx_theme"
html_title = f"chassisopt {__version__}"
html_theme_options = {
    "navigation_depth": 3,
    "show_toc_level": 2,
    "secondary_sidebar_items": ["page-toc"],
}
html_static_path: list[str] = []
html_show_sourcelink = False
