"""Sphinx configuration of the lammpsgran site: ``make docs`` builds it into docs/_build/html.

Offline by construction: the Furo theme ships its styles and scripts, no font or script comes
from a CDN, and no page holds math (MyST's dollarmath is off and no docstring uses
``:math:``), so Sphinx never adds MathJax; ``tests/docs/test_build.py`` fails on any remote
``<script>``, stylesheet or font.  The generated tables (evidence, figures) are written into
docs/_generated/ at the start of every build by ``_ext/lammpsgran_docs.py``, from the data
files that hold the measurements.
"""
from __future__ import annotations

import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE / "_ext"))

import lammpsgran  # noqa: E402

project = "lammpsgran"
author = "the lammpsgran authors"
copyright = "2026, the lammpsgran authors"
release = lammpsgran.__version__
version = release

extensions = [
    "myst_parser",
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.napoleon",
    "lammpsgran_docs",
]

source_suffix = {".md": "markdown", ".rst": "restructuredtext"}
root_doc = "index"
exclude_patterns = ["_build", "_generated", "Thumbs.db", ".DS_Store"]
templates_path = ["_templates"]

# MyST: the README's prose as it was; headings get anchors for [](page.md#anchor) links
myst_enable_extensions = ["colon_fence", "deflist", "attrs_inline"]
myst_heading_anchors = 4

# the API reference: autosummary recurses the package, so new modules appear by themselves
autosummary_generate = True
autosummary_imported_members = False
# a name a package re-exports (its __all__) is documented once, where it is defined
autodoc_default_options = {"members": True, "show-inheritance": True,
                           "member-order": "bysource", "ignore-module-all": True}
autodoc_typehints = "description"
autodoc_typehints_description_target = "documented_params"
autodoc_mock_imports: list[str] = []
napoleon_numpy_docstring = True
napoleon_google_docstring = False
napoleon_use_rtype = False
napoleon_preprocess_types = True   # "strict" or "inertial": literals, not classes

# nitpicky (-n): every project cross-reference must resolve.  Names of other projects
# (NumPy, the standard library, MDAnalysis, Dask, matplotlib) cannot: the build is offline,
# with no intersphinx inventories to fetch, so their dotted names are accepted as plain text.
nitpicky = True
nitpick_ignore_regex = [
    (r"py:.*", r"(numpy|np|scipy|matplotlib|MDAnalysis|dask|distributed|pandas|pyarrow|"
               r"jinja2|tqdm|psutil|lammps|pytest|_pytest|hypothesis|dask_jobqueue|pathlib|"
               r"collections|typing|types|os|io|argparse|subprocess|signal|threading|json|"
               r"enum|dataclasses|concurrent|tomllib|abc|contextlib|datetime|re|functools|"
               r"numbers|socket|shutil|tempfile|logging|ctypes|multiprocessing|weakref|"
               r"itertools|gzip|collections\.abc)(\..*)?"),
    (r"py:.*", r"(NoneType|Path|PathLike|ndarray|ArrayLike|NDArray|Callable|Iterable|Iterator|"
               r"Sequence|Mapping|MutableMapping|Any|Literal|Self|Generator|IO|TextIO|"
               r"Figure|Axes|Universe|AtomGroup|Client|Future|DataFrame|Namespace|"
               r"ArgumentParser|Popen|Enum|IntEnum|Protocol|TypeVar|ClassVar|"
               r"optional|array|array-like|callable|iterable|iterator|mapping|sequence|path-like)"),
]

html_theme = "furo"
html_title = f"lammpsgran {release}"
html_static_path = ["_static"]
html_css_files = ["lammpsgran.css"]
html_theme_options = {
    "source_repository": "",
    "navigation_with_keys": True,
}
html_show_sourcelink = False
html_copy_source = False
