"""Sphinx configuration of the softfall documentation.

Why Sphinx with the PyData theme: it is what softfall's neighbours (pvlib, PyBaMM, xarray) use,
so their users find the same layout; autodoc with napoleon reads the numpydoc docstrings the
code already has, sphinx-click documents the command line from click itself, and myst-nb reads
the Markdown pages and runs and renders the example notebooks (so the test that builds these
pages, tests/test_docs.py, is also the one that runs the notebooks: a notebook that fails fails
the build).
Build: ``sphinx-build -W --keep-going -b html docs docs/_build/html``.
"""

import shutil
from pathlib import Path

import softfall

HERE = Path(__file__).resolve().parent
GENERATED = HERE / "_generated"

project = "softfall"
author = "softfall developers"
copyright = "2026, softfall developers"
release = version = softfall.__version__

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.napoleon",
    "sphinx.ext.mathjax",
    "sphinx_click",
    "myst_nb",
]
source_suffix = {".md": "myst-nb", ".ipynb": "myst-nb"}
exclude_patterns = ["_build", "README.md"]
myst_enable_extensions = ["dollarmath", "colon_fence"]
myst_heading_anchors = 3
nb_execution_mode = "force"  # every build runs every notebook (a few seconds each)
nb_execution_raise_on_error = True
nb_execution_timeout = 300

autodoc_member_order = "bysource"
autodoc_typehints = "description"
autodoc_default_options = {"members": True, "undoc-members": False}
napoleon_numpy_docstring = True
napoleon_google_docstring = False
napoleon_use_ivar = True

html_theme = "pydata_sphinx_theme"
html_title = f"softfall {release}"
html_theme_options = {"navigation_with_keys": False}


def _soil_table() -> str:
    """The shipped soil sets as a Markdown table, from :func:`softfall.builtin_soils`."""
    rows = ["| set | n [-] | k_c [kN/m^(n+1)] | k_phi [kN/m^(n+2)] | c [kPa] | density [g/cm^3] "
            "| multipass | Wong | source |", "|" + " --- |" * 9]
    for name, soil in softfall.builtin_soils().items():
        density = "-" if soil.density is None else f"{soil.density / 1e3:g}"
        rows.append(f"| `{name}` | {soil.n:g} | {soil.k_c / 1e3:.4g} | {soil.k_phi / 1e3:.6g} | "
                    f"{soil.cohesion / 1e3:.4g} | {density} | "
                    f"{'yes' if soil.has_multipass else '-'} | {'yes' if soil.has_wong else '-'} "
                    f"| {soil.source.replace('|', '/')} |")
    return "\n".join(rows) + "\n"


def _generate(app) -> None:
    """Write what the pages include from the code and the repository at build time: the soil
    table and the example notebooks."""
    GENERATED.mkdir(exist_ok=True)
    (GENERATED / "soils-table.md").write_text(_soil_table(), encoding="utf-8")
    notebooks = GENERATED / "notebooks"
    shutil.rmtree(notebooks, ignore_errors=True)
    shutil.copytree(HERE.parent / "examples" / "notebooks", notebooks,
                    ignore=shutil.ignore_patterns(".ipynb_checkpoints"))


def setup(app):
    app.connect("builder-inited", _generate)
