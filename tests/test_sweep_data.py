"""A sweep's Dataset keeps its grid: one dimension per grid axis, ``sample`` for random draws,
units and long names on every variable, the spec and softfall's version as attributes."""

import numpy as np
import pandas as pd
import pytest
import xarray as xr

import softfall
from softfall.batch import simulate_many
from softfall.sweep import plan_sweep, run_sweep

from helpers import EXAMPLES

SPEC = """# a small sweep: 3 heights x 2 dampings, 2 draws of k_phi each (non-ASCII: ±)
scenario = "{paper}"
samples = 2
seed = 4
[axes]
drop_height = {{ values = [0.3, 0.05, 0.15] }}
suspension_damping = {{ start = 50.0, stop = 300.0, num = 2 }}
k_phi = {{ distribution = "uniform", low = 1.2e6, high = 1.6e6 }}
[plot]
x = "drop_height"
y = "suspension_damping"
"""


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    folder = tmp_path_factory.mktemp("sweep")
    spec = folder / "spec.toml"
    spec.write_text(SPEC.format(paper=EXAMPLES / "paper.toml"), encoding="utf-8")
    plan = plan_sweep(spec, folder / "out")
    dataset = run_sweep(plan)
    return plan, dataset, xr.load_dataset(folder / "out" / "sweep.nc")


def test_grid_axes_are_dimensions_and_draws_are_samples(swept):
    plan, dataset, saved = swept
    assert dataset["sinkage_max"].dims == ("drop_height", "suspension_damping", "sample", "fall")
    assert dataset["falls"].dims == ("drop_height", "suspension_damping", "sample")
    np.testing.assert_array_equal(saved["drop_height"], [0.3, 0.05, 0.15])  # spec order kept
    np.testing.assert_array_equal(saved["suspension_damping"], [50.0, 300.0])
    assert saved["input_k_phi"].dims == ("drop_height", "suspension_damping", "sample")
    assert "case" not in saved.dims and "input_drop_height" not in saved


def test_each_grid_cell_holds_its_own_case(swept, paper):
    """Every cell equals the same case run alone through simulate_many (flat, by case)."""
    plan, _, saved = swept
    flat = simulate_many(paper, plan.cases)
    assert flat.sizes["case"] == 12  # simulate_many's own Dataset stays flat
    for case, row in plan.cases.iterrows():
        sample = case % 2
        cell = saved.sel(drop_height=row["drop_height"],
                         suspension_damping=row["suspension_damping"], sample=sample)
        assert float(cell["input_k_phi"]) == row["k_phi"]
        np.testing.assert_array_equal(cell["sinkage_max"], flat["sinkage_max"].isel(case=case))
        assert int(cell["falls"]) == int(flat["falls"].isel(case=case))


def test_every_variable_has_units_and_a_long_name(swept):
    _, _, saved = swept
    unitless = {"fall", "sample", "falls", "termination", "error", "warnings"}
    for name in [*saved.data_vars, *saved.coords]:
        assert saved[name].attrs.get("long_name"), name
        if name not in unitless:
            assert saved[name].attrs.get("units"), name
    assert saved["drop_height"].attrs["units"] == "m"
    assert saved["suspension_damping"].attrs["units"] == "N s/m"
    assert saved["sinkage_max"].attrs["units"] == "m"


def test_spec_and_version_are_attributes(swept):
    _, _, saved = swept
    assert saved.attrs["spec"] == SPEC.format(paper=EXAMPLES / "paper.toml")
    assert saved.attrs["softfall_version"] == softfall.__version__
    assert '"drop_height": 0.1' in saved.attrs["scenario"]  # the base scenario


def test_a_grid_without_draws_has_no_sample_dimension(tmp_path):
    spec = tmp_path / "spec.toml"
    spec.write_text(f'scenario = "{EXAMPLES / "paper.toml"}"\n'
                    '[axes]\nforce_law = { values = ["triangular", "bekker-arc"] }\n'
                    'max_falls = { values = [1, 2, 3] }\n')
    dataset = run_sweep(plan_sweep(spec, tmp_path / "out"))
    assert dataset["falls"].dims == ("force_law", "max_falls")
    saved = xr.load_dataset(tmp_path / "out" / "sweep.nc")
    assert list(saved["force_law"].values) == ["triangular", "bekker-arc"]
    # the paper's rover falls more than 3 times: each case is capped at its max_falls
    np.testing.assert_array_equal(saved["falls"].sel(force_law="bekker-arc"), [1, 2, 3])


def test_heatmap_has_units_a_discrete_colour_bar_and_marks_capped_cells(tmp_path):
    from softfall.sweep import heatmap

    spec = tmp_path / "spec.toml"
    spec.write_text(f'scenario = "{EXAMPLES / "paper.toml"}"\n'
                    '[axes]\ndrop_height = { values = [0.02, 0.3] }\n'
                    'max_falls = { values = [2, 50] }\n')
    dataset = run_sweep(plan_sweep(spec, tmp_path / "out"))
    figure = heatmap(dataset, "drop_height", "max_falls")
    sinkage, falls, *bars = figure.axes
    assert sinkage.get_xlabel() == "drop_height [m]" and falls.get_ylabel() == "max_falls [-]"
    falls_bar = next(bar for bar in bars if bar.get_ylabel() == "falls [-]")
    ticks = falls_bar.get_yticks()
    np.testing.assert_array_equal(ticks, np.round(ticks))  # whole counts
    mesh = falls.collections[0]
    assert mesh.norm.__class__.__name__ == "BoundaryNorm"
    counts = dataset["falls"].transpose("max_falls", "drop_height").to_numpy()
    assert mesh.cmap.N == counts.max() - counts.min() + 1  # one colour per count
    capped = (dataset["termination"] == 1).transpose("max_falls", "drop_height").to_numpy()
    assert capped[0].all() and not capped[1].all()  # 2 falls cap both heights, 50 does not
    marks = next(line for line in falls.get_lines() if "capped" in line.get_label())
    assert len(marks.get_xdata()) == capped.sum()
    assert f"{capped.sum()} of 4 cells capped" in falls.get_title()


def test_simulate_many_keeps_its_flat_case_dataset(paper):
    flat = simulate_many(paper, pd.DataFrame({"drop_height": [0.05, 0.1]}))
    assert flat["sinkage_max"].dims == ("case", "fall")
    assert flat["input_drop_height"].attrs["units"] == "m"
