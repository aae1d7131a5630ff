"""Sphinx configuration of lift_drake's documentation site.

Build it with ``python3 -m sphinx -W -b html docs output/docs`` after
``pip install -e '.[docs]'``. The Markdown pages and the notebooks are read
by MyST-NB; the notebooks are executed while the site is built (in a
temporary folder, so that nothing they write lands in ``docs/``) and a
cell that raises fails the build; the API reference is autodoc's reading
of the docstrings.
"""

import importlib.metadata

project = "lift_drake"
author = "the lift_drake developers"
release = importlib.metadata.version("lift_drake")
version = release

extensions = ["myst_nb", "sphinx.ext.autodoc"]
exclude_patterns = ["_build", "**/.ipynb_checkpoints"]
source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb"}

# Headings up to ### get anchors, so pages can link to a section.
myst_heading_anchors = 3

# Every notebook runs on every build; no per-cell time limit (the result
# must not depend on the machine's speed); an error fails the build.
nb_execution_mode = "force"
nb_execution_in_temp = True
nb_execution_timeout = -1
nb_execution_raise_on_error = True
nb_execution_show_tb = True

autodoc_member_order = "bysource"
autodoc_default_options = {"members": True, "show-inheritance": True}
# Several configuration dataclasses have a field named ``type`` (a drive's,
# a fault's, a joint's): the annotation ``type`` of a few signatures is
# then ambiguous to the Python domain, which warns; it resolves to the
# builtin either way.
suppress_warnings = ["ref.python"]

html_theme = "alabaster"
html_title = "lift_drake"
html_theme_options = {"description": "Scissor lifts on Drake",
                      "page_width": "1180px", "sidebar_width": "240px"}


def _literal_bars(app, what, name, obj, options, lines):
    """The docstrings write |x| for an absolute value or a norm, which
    reStructuredText reads as a substitution: escaped, they print as
    written."""
    for i, line in enumerate(lines):
        lines[i] = line.replace("|", "\\|")


def setup(app):
    app.connect("autodoc-process-docstring", _literal_bars)
