# Sphinx configuration of the gpcomp documentation site (tools/build-docs.sh builds it).
# The build copies docs/ to BUILD/docs/src and adds _generated/ there (each tool's --help, the
# tutorial's plots, Doxygen's XML); GPCOMP_BUILD names BUILD.
import os
import re
import sys

here = os.path.dirname(os.path.abspath(__file__))
build = os.environ.get("GPCOMP_BUILD", "")
source_root = os.environ.get("GPCOMP_SOURCE", os.path.dirname(here))

with open(os.path.join(source_root, "CMakeLists.txt")) as f:
    release = re.search(r"project\(gpcomp VERSION ([0-9.]+)", f.read()).group(1)
version = release
project = "gpcomp"
author = "the gpcomp developers"
copyright = "the gpcomp developers"

extensions = ["myst_parser", "sphinx.ext.autodoc", "breathe"]
myst_heading_anchors = 3
source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
exclude_patterns = ["_build"]
html_theme = "sphinx_rtd_theme"
html_title = f"gpcomp {release}"
html_static_path = []
# Offline: no remote fonts, no MathJax (the pages write their formulas as code).
html_theme_options = {"navigation_depth": 3}
# file:// pages cannot fetch the pages' sources for the search summaries.
html_show_search_summary = False

# The Python API, from the built package (BUILD/python).
if build:
    sys.path.insert(0, os.path.join(build, "python"))
autodoc_member_order = "bysource"
autodoc_typehints = "description"

# The C++ API, from Doxygen's XML of include/ (tools/build-docs.sh runs Doxygen first).
breathe_projects = {"gpcomp": os.environ.get("GPCOMP_DOXYGEN_XML", os.path.join(build, "docs", "doxygen", "xml"))}
breathe_default_project = "gpcomp"
breathe_domain_by_extension = {"hpp": "cpp", "h": "c"}


# The package's docstrings are plain text (aligned option tables, formulas like |t - t'|), not
# reStructuredText: show each one as it is written.
def _docstring_as_written(app, what, name, obj, options, lines):
    if lines:
        lines[:] = ["::", ""] + ["   " + line for line in lines] + [""]


def setup(app):
    app.connect("autodoc-process-docstring", _docstring_as_written)
