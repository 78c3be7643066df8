"""The result in a notebook: its repr, HTML, plot accessor, xarray form and reading it back."""

import warnings

import numpy as np
import pandas as pd
import pytest
from matplotlib.axes import Axes
from matplotlib.figure import Figure

import softfall
from softfall import SoftfallInputError, load_result, simulate

from helpers import EXAMPLES, modified


@pytest.fixture(scope="module")
def result():
    scenario = softfall.load_scenario(EXAMPLES / "paper.toml")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the paper's density leaves the law's range (tested)
        return simulate(scenario)


def test_repr_is_short_and_says_what_the_run_found(result):
    text = repr(result)
    assert len(text) < 1000
    first = text.splitlines()[0]
    for part in ("'paper'", "engine fast", f"{len(result.falls)} falls",
                 f"ended by {result.termination}", f"{result.energy_residual:.2e}"):
        assert part in first
    # the first rows of the per-fall table, the rest counted
    assert "sinkage_max [m]" in text
    assert f"{result.falls['sinkage_max [m]'].iloc[0]:.4g}" in text
    assert f"... {len(result.falls) - 3} more falls" in text
    assert f"{result.falls['sinkage_max [m]'].iloc[3]:.4g}" not in text


def test_html_repr_is_a_table_with_the_warnings(result):
    page = result._repr_html_()
    assert page.startswith("<div>") and page.endswith("</div>")
    assert page.count("<tr") == 1 + 3  # header and three falls
    assert "engine fast" in page and "<details>" in page
    assert result.warnings
    for message in result.warnings:  # each warning, as escaped text
        assert message.replace("'", "&#x27;") in page
    assert len(page) < 4000


@pytest.mark.parametrize("name", ["displacements", "force_time", "force_sinkage", "energy"])
def test_plot_accessor_returns_axes_of_the_results_data(result, name):
    axes = getattr(result.plot, name)()
    assert isinstance(axes, Axes)
    assert "paper" in axes.get_title()
    lines = axes.get_lines()
    assert lines
    if name == "displacements":
        wheel = next(line for line in lines if line.get_label() == "wheel z_us")
        np.testing.assert_array_equal(wheel.get_ydata(), result.timeseries["z_us [m]"] * 1e3)
    if name == "energy":
        total = next(line for line in lines if line.get_label() == "sum")
        np.testing.assert_array_equal(total.get_ydata(), result.energy["total [J]"])
        assert axes.get_ylabel() == "energy [J]"


def test_to_xarray_has_time_as_coordinate_and_cf_attributes(result):
    dataset = result.to_xarray()
    assert dataset["z_us"].dims == ("time",)
    np.testing.assert_array_equal(dataset["time"], result.timeseries["time [s]"])
    assert dataset["time"].attrs["units"] == "s"
    assert dataset["sinkage_max"].attrs["units"] == "m"
    assert dataset["work_exact_over_triangle"].attrs["units"] == "1"
    for name in [*dataset.data_vars, *dataset.coords]:
        assert dataset[name].attrs["long_name"], name
        if name not in ("fall", "stage", "fall_of_sample"):
            assert dataset[name].attrs["units"], name
    # the per-fall impact loss and the audit's running one are both kept
    np.testing.assert_array_equal(dataset["impact_loss"], result.falls["impact_loss [J]"])
    np.testing.assert_array_equal(dataset["impact_loss_cumulative"],
                                  result.energy["impact_loss [J]"])
    line, = dataset["z_us"].plot.line(ax=Figure().subplots())  # drawn against time
    np.testing.assert_array_equal(line.get_xdata(), result.timeseries["time [s]"])


def _assert_same(loaded, original):
    for table in ("falls", "timeseries", "energy"):
        pd.testing.assert_frame_equal(getattr(loaded, table), getattr(original, table),
                                      check_exact=True)
    assert loaded.scenario == original.scenario
    assert (loaded.termination, loaded.energy_residual, loaded.warnings, loaded.engine) == (
        original.termination, original.energy_residual, original.warnings, original.engine)


def test_load_result_reads_a_saved_folder_and_its_netcdf_back(result, tmp_path):
    result.save(tmp_path / "out")
    _assert_same(load_result(tmp_path / "out"), result)
    _assert_same(load_result(tmp_path / "out" / "result.nc"), result)


def test_load_result_of_the_reference_engine_with_wong_memory(paper, tmp_path):
    scenario = modified(paper, options={"memory": "wong", "soil_change": "none"},
                        run={"max_falls": 2})
    original = simulate(scenario, engine="reference")
    assert "engine reference" in repr(original)
    assert "elastic" in set(original.timeseries["stage"])
    original.save(tmp_path)
    _assert_same(load_result(tmp_path), original)


def test_load_result_of_a_missing_path_is_one_clear_error(tmp_path):
    with pytest.raises(SoftfallInputError, match="no such file"):
        load_result(tmp_path / "nowhere")
    with pytest.raises(SoftfallInputError, match="no such file"):
        load_result(tmp_path)  # a folder without result.nc


@pytest.mark.parametrize("engine", ["fast", "reference"])
def test_simulate_raises_the_warnings_and_tables_are_built_when_first_read(paper, engine):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        run = simulate(paper, engine=engine)
        raised = [str(w.message) for w in caught]
        assert raised and raised == run.warnings  # the paper's density leaves the law's range
        assert all(w.filename == __file__ for w in caught)  # pointing at simulate's caller
        assert not {"falls", "timeseries", "energy"} & set(vars(run))  # none built yet
        falls, series, energy = run.falls, run.timeseries, run.energy
        assert len(caught) == len(raised)  # reading them raises nothing more
    assert run.falls is falls and run.timeseries is series and run.energy is energy  # kept
    assert falls["fall"].tolist() == list(range(1, len(falls) + 1))
    assert series["fall"].dtype == np.int64 and energy["time [s]"].equals(series["time [s]"])
    assert set(series["stage"]) <= {"sinkage", "dwell", "pull-out", "elastic"}
    assert run.energy_residual == float(energy["residual [-]"].abs().max())
