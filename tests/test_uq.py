"""Uncertainty propagation: the copula keeps the correlations a spec asks for, and the
percentiles and exceedance probabilities of a known distribution come out as its closed form."""

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from softfall.study import read_study
from softfall.uq import run_uq

from helpers import EXAMPLES

SPEC = f"""scenario = "{EXAMPLES / 'dry-sand.toml'}"
method = "{{method}}"
samples = 4096
seed = 7
percentiles = [10, 50, 90]
correlation = [["k_c", "k_phi", -0.7], ["drop_height", "k_phi", 0.4]]
[inputs]
"drop_height [cm]" = {{{{ distribution = "uniform", low = 10, high = 30 }}}}
"k_c [kN/m^(n+1)]" = {{{{ distribution = "triangular", low = 0, mode = 1, high = 2 }}}}
"k_phi [kN/m^(n+2)]" = {{{{ distribution = "lognormal", median = 1500, sigma = 0.2 }}}}
[exceed]
"sinkage_max_first [cm]" = 25
"""


@pytest.mark.parametrize("method", ["qmc", "mc"])
def test_marginals_correlations_percentiles_and_exceedance_are_the_closed_forms(tmp_path,
                                                                               method):
    path = tmp_path / "uq.toml"
    path.write_text(SPEC.format(method=method))
    study = read_study(path, "uq")

    def drop_height_as_the_output(cases):  # an output whose distribution is known: U(0.1, 0.3)
        return pd.DataFrame({"sinkage_max_first": cases["drop_height"]})

    result = run_uq(study, drop_height_as_the_output)
    cases = result.cases
    # Gaussian copula: the normal scores of the inputs have the asked correlations (the
    # sampling error of a correlation from 4096 draws is about (1 - rho^2)/64 < 0.016: 0.05)
    scores = stats.norm.ppf(np.column_stack([
        stats.uniform(0.1, 0.2).cdf(cases["drop_height"]),
        stats.triang(0.5, 0, 2000).cdf(cases["k_c"]),
        stats.lognorm(0.2, scale=1.5e6).cdf(cases["k_phi"])]))
    correlation = np.corrcoef(scores.T)
    assert correlation[1, 2] == pytest.approx(-0.7, abs=0.05)
    assert correlation[0, 2] == pytest.approx(0.4, abs=0.05)
    assert correlation[0, 1] == pytest.approx(0.0, abs=0.05)
    # and each keeps its marginal (Kolmogorov-Smirnov against the law, in SI)
    assert stats.kstest(cases["k_phi"], stats.lognorm(0.2, scale=1.5e6).cdf).pvalue > 0.01
    assert stats.kstest(cases["k_c"], stats.triang(0.5, 0, 2000).cdf).pvalue > 0.01
    # percentiles of U(0.1, 0.3): 0.12, 0.2, 0.28 (to 0.005: 4096 draws); P(> 0.25 m) = 1/4
    row = result.statistics.set_index("output").loc["sinkage_max_first"]
    for percentile, value in ((10, 0.12), (50, 0.2), (90, 0.28)):
        assert row[f"p{percentile}"] == pytest.approx(value, abs=0.005)
    exceed = result.exceedance.iloc[0]
    assert exceed["threshold"] == pytest.approx(0.25)
    assert exceed["low"] <= 0.25 <= exceed["high"]
    assert exceed["high"] - exceed["low"] < 0.03  # Wilson, n = 4096: about 2 x 1.96 x 0.0068
