"""The documentation builds with warnings as errors (a broken reference or docstring fails), and
runs the example notebooks of examples/notebooks/ as it does (a failing cell fails the build)."""

import subprocess
import sys
from pathlib import Path

import softfall
import softfall.cli

ROOT = Path(__file__).resolve().parent.parent


def test_docs_build_without_warnings(tmp_path):
    out = tmp_path / "html"
    build = subprocess.run(
        [sys.executable, "-m", "sphinx", "-W", "--keep-going", "-q", "-b", "html",
         str(ROOT / "docs"), str(out)], capture_output=True, text=True, timeout=600)
    assert build.returncode == 0, build.stderr[-3000:]
    cli = (out / "cli.html").read_text(encoding="utf-8")
    for command in softfall.cli.main.commands:
        assert f"softfall {command}" in cli, command
    api = (out / "api.html").read_text(encoding="utf-8")
    for name in ("softfall.simulate", "softfall.load_result", "softfall.batch.simulate_many",
                 "softfall.SimulationResult.to_xarray"):
        assert f'id="{name}"' in api, name
    soils = (out / "soils.html").read_text(encoding="utf-8")
    for name, soil in softfall.builtin_soils().items():  # the table is made from the package
        assert name in soils and soil.source.split()[0] in soils, name
    notebooks = sorted((ROOT / "examples" / "notebooks").glob("*.ipynb"))
    assert len(notebooks) == 3
    for notebook in notebooks:
        page = (out / "_generated" / "notebooks" / f"{notebook.stem}.html").read_text(
            encoding="utf-8")
        assert "<img" in page, f"{notebook.stem}: no figure was drawn"  # outputs rendered
        assert "output traceback" not in page and "Traceback" not in page, notebook.stem
    started = (out / "getting-started.html").read_text(encoding="utf-8")
    assert "The first reproduces the paper" in started  # the README's Quickstart
