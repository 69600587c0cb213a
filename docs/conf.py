"""Sphinx configuration of railvti's documentation (``make docs``)."""

from importlib.metadata import version as _version

project = "railvti"
author = "the railvti authors"
release = _version("railvti")
version = release

extensions = [
    "myst_parser",
    "numpydoc",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
]

source_suffix = {".rst": "restructuredtext", ".md": "markdown"}
root_doc = "index"
exclude_patterns = ["_build", "Thumbs.db", ".DS_Store"]

# the API pages are generated from the docstrings at every build (docs/generated/)
autosummary_generate = True
autodoc_typehints = "none"  # numpydoc's Parameters sections carry the types, with units
autodoc_member_order = "bysource"
# a class page documents its public methods and properties; its fields are in its
# numpydoc Attributes or Parameters section
autodoc_default_options = {"members": True, "undoc-members": False}
numpydoc_show_class_members = False
numpydoc_class_members_toctree = False

myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3

html_theme = "furo"
html_title = f"railvti {release}"
