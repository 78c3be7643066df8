"""Soil parameters from plate-sinkage (bevameter) tests, and synthetic tests to check them.

Input is a table with one row per reading (CSV or DataFrame):

``plate_size [m]`` (or [cm], [mm])
    the plate's width (rectangular) or diameter (circular); Bekker's ``b`` is the smaller
    dimension, i.e. the width or the radius.
``plate_shape``
    ``rectangular`` or ``circular`` (optional; rectangular if absent).
``sinkage [m]`` (or [cm], [mm]) and ``pressure [Pa]`` (or [kPa])
    one reading.
``branch`` and ``cycle`` (optional)
    ``loading`` or ``unloading``, and the number of the load cycle the reading belongs to; rows
    without them are loading readings of cycle 1.

Fits (each returns values, standard errors from the Jacobian, R^2 and RMSE): Bernstein per plate
(Eq. 1, log-log line); Bekker (Eq. 2) by the classical two-plate log-log method (the paper's
Section 1) and by nonlinear least squares on all loading readings, in log pressure (readings
carry relative errors); Upadhyaya (Eq. 3); Reece (Eq. 4) from Upadhyaya's constants by Eq. (5)
given cohesion and unit weight; Wong's unloading moduli (Eq. 8) from the unloading branches,
with ``k_0, k_uA >= 0`` so that ``k_A > 0`` (standard errors by bootstrap).
"""

import functools
import io
import warnings
from dataclasses import dataclass, field

import numpy as np
import pandas as pd
import tomli_w
from scipy.optimize import least_squares, nnls

from .errors import SoftfallInputError
from .pressure_sinkage import bekker_pressure, upadhyaya_pressure, wong_unloading_modulus
from .rules import FINITE, NONNEGATIVE, RULES, Rule
from .units import read_text, split_key, to_si

#: Above this |correlation| of k_c and k_phi the plates are too alike to tell them apart.
CORRELATION_LIMIT = 0.95
#: Normal quantile of the reported 95 % intervals.
Z95 = 1.959963984540054

#: The file of Bekker's estimates and their covariance that ``softfall fit`` writes beside
#: ``soil.toml`` (see :func:`covariance_table`).
COVARIANCE_FILE = "soil-covariance.csv"

UNIT_KINDS = {"plate_size": "length", "sinkage": "length", "pressure": "pressure"}
#: The rule of each column (SI); pressure at most 1 GPa, several times the crushing strength of
#: rock, which no soil bears.
COLUMN_RULES = {"plate_size": RULES["plate_size"], "sinkage": NONNEGATIVE,
                "pressure": Rule(0.0, 1e9)}


@dataclass
class Fit:
    """One model's fit: parameter values and standard errors (SI), quality, warnings."""

    model: str
    values: dict
    errors: dict
    units: dict
    r_squared: float
    rmse: float
    warnings: list = field(default_factory=list)
    correlation: float = float("nan")
    rmse_unit: str = "Pa"
    #: Covariance of the estimates (SI), rows and columns in the order of `values`; None where
    #: the fit does not give one.
    covariance: np.ndarray | None = None

    def interval(self, name):
        """95 % confidence interval of a parameter (normal approximation)."""
        return (self.values[name] - Z95 * self.errors[name],
                self.values[name] + Z95 * self.errors[name])

    def table(self) -> pd.DataFrame:
        rows = [{"model": self.model, "parameter": name, "value": value,
                 "standard error": self.errors[name], "unit": self.units[name],
                 "R^2": self.r_squared, "RMSE": self.rmse, "RMSE unit": self.rmse_unit}
                for name, value in
                self.values.items()]
        return pd.DataFrame(rows)


def _read_csv(path) -> pd.DataFrame:
    """A plate-test CSV file as a DataFrame, or a one-line error naming what is wrong."""
    text = read_text(path, "plate-test file")
    try:
        with warnings.catch_warnings():  # a row longer than the header: an error, not a warning
            warnings.simplefilter("error", pd.errors.ParserWarning)
            return pd.read_csv(io.StringIO(text), index_col=False)
    except pd.errors.ParserWarning:
        raise SoftfallInputError(f"plate-test file {str(path)!r}: a row has more fields than "
                                 "the header") from None
    except pd.errors.EmptyDataError:
        raise SoftfallInputError(f"plate-test file {str(path)!r}: is empty (no header, no "
                                 "readings)") from None
    except pd.errors.ParserError as error:
        detail = str(error).strip().splitlines()[-1]
        raise SoftfallInputError(f"plate-test file {str(path)!r}: not a valid CSV table "
                                 f"({detail})") from None


def _plate_columns(data: pd.DataFrame) -> dict:
    """The table's known columns by quantity name (SI), each given once."""
    found, given = {}, {}
    for column in data.columns:
        name, unit = split_key(str(column))
        if name in given:
            raise SoftfallInputError(f"columns {given[name]!r} and {str(column)!r}: the same "
                                     f"quantity {name!r} is given twice; keep one")
        if name in UNIT_KINDS:
            values = FINITE.check_array(f"column {str(column)!r}", data[column].to_numpy())
            found[name] = COLUMN_RULES[name].check_array(
                f"column {str(column)!r}", to_si(f"column {column!r}", values, unit,
                                                 UNIT_KINDS[name]))
        elif name == "cycle":
            found[name] = RULES["count"].check_array("column 'cycle'", pd.to_numeric(
                data[column], errors="coerce").to_numpy()).astype(int)
        elif name in ("plate_shape", "branch"):
            found[name] = data[column].astype(str).str.strip().to_numpy()
        else:
            continue
        given[name] = str(column)
    return found


def read_plate_tests(data) -> pd.DataFrame:
    """Check and convert a plate-test table to SI columns ``b, shape, sinkage, pressure,
    branch, cycle``; `data` is a CSV path or a DataFrame. Data Bekker's law cannot be fitted
    to are refused here, before any fit starts."""
    if not isinstance(data, pd.DataFrame):
        data = _read_csv(data)
    if data.empty:
        raise SoftfallInputError("plate-test data: no readings (the table has no rows)")
    found = _plate_columns(data)
    for name in UNIT_KINDS:
        if name not in found:
            raise SoftfallInputError(
                f"plate-test data: missing column '{name} [unit]' (columns: plate_size [m], "
                "plate_shape, sinkage [m], pressure [Pa], optional branch and cycle)")
    shape = pd.Series(found.get("plate_shape", ["rectangular"] * len(data)))
    if not shape.isin(["rectangular", "circular"]).all():
        bad = shape[~shape.isin(["rectangular", "circular"])].iloc[0]
        raise SoftfallInputError(f"column 'plate_shape': {bad!r} is not 'rectangular' or "
                                 "'circular'")
    branch = pd.Series(found.get("branch", ["loading"] * len(data)))
    if not branch.isin(["loading", "unloading"]).all():
        bad = branch[~branch.isin(["loading", "unloading"])].iloc[0]
        raise SoftfallInputError(f"column 'branch': {bad!r} is not 'loading' or 'unloading'")
    table = pd.DataFrame({
        "b": np.where(shape == "circular", found["plate_size"] / 2, found["plate_size"]),
        "shape": shape, "sinkage": found["sinkage"], "pressure": found["pressure"],
        "branch": branch, "cycle": found.get("cycle", np.ones(len(data), dtype=int)),
    })
    for (b, cycle), group in table[table["branch"] == "loading"].groupby(["b", "cycle"]):
        if np.any(np.diff(group["sinkage"].to_numpy()) <= 0):
            raise SoftfallInputError(
                f"plate b = {b:g} m, cycle {cycle}: loading sinkage must increase from row to "
                "row (non-monotonic loading data)")
    _check_bekker_can_fit(table)
    return table


def _check_bekker_can_fit(table) -> None:
    """Refuse data Bekker's law, which every fit of ``softfall fit`` includes, cannot be fitted
    to: it needs plates of two sizes, each with two loading readings, and pressure that changes
    with sinkage on one of them at least (flat readings give n = 0; a soil's n must be > 0)."""
    b, _, p = _loading(table)
    _need_two_plates(b, "bekker")
    if all(np.ptp(p[b == size]) == 0 for size in np.unique(b)):
        raise SoftfallInputError(
            f"plate-test data: pressure is the same at every loading sinkage of each plate "
            f"({p[0]:g} Pa on plate b = {b[0]:g} m): Bekker's n (> 0) needs pressure that "
            "changes with sinkage")


def _loading(table):
    """Plate size, sinkage and pressure of the loading readings a fit can use (both > 0), at
    least two on each plate (a line through them in log-log)."""
    chosen = table[(table["branch"] == "loading") & (table["sinkage"] > 0)
                   & (table["pressure"] > 0)]
    counts = chosen.groupby("b").size()
    if len(counts) == 0 or counts.min() < 2:
        raise SoftfallInputError(
            "plate-test data: each plate needs two or more loading readings with sinkage > 0 "
            f"and pressure > 0; found {dict(counts.items()) or 'none'} (by plate b [m])")
    return chosen["b"].to_numpy(), chosen["sinkage"].to_numpy(), chosen["pressure"].to_numpy()


def _need_two_plates(b, model):
    if len(np.unique(b)) < 2:
        raise SoftfallInputError(f"model {model!r} needs plates of two or more sizes; the data "
                                 f"have one (b = {b[0]:g} m)")


def _refuse_float_errors(fit):
    """`fit` with floating-point overflow, division by zero or 0/0 (readings too large or too
    small for the floats of the fit) refused in one line, not passed on as numpy's warnings."""

    @functools.wraps(fit)
    def checked(*args, **kwargs):
        try:
            with np.errstate(over="raise", divide="raise", invalid="raise"):
                return fit(*args, **kwargs)
        except FloatingPointError as error:
            raise SoftfallInputError(
                f"plate-test data: the fit cannot be computed from these readings ({error}): "
                "their values are too large or too small for floating point"
            ) from None

    return checked


def _quality(predicted, measured):
    """R^2 (NaN where the measured values are all alike: nothing to explain) and RMSE."""
    residual = measured - predicted
    total = np.sum((measured - measured.mean()) ** 2)
    r_squared = 1.0 - np.sum(residual**2) / total if total > 0 else float("nan")
    return r_squared, float(np.sqrt(np.mean(residual**2)))


def _least_squares(model_pressure, start, b, z, p):
    """Fit in log pressure; standard errors from the Jacobian at the optimum."""
    result = least_squares(lambda theta: np.log(model_pressure(theta, b, z)) - np.log(p),
                           start, x_scale="jac", xtol=1e-15, ftol=1e-15, gtol=1e-15,
                           max_nfev=10000)
    dof = max(len(p) - len(start), 1)
    variance = 2 * result.cost / dof
    try:
        covariance = np.linalg.inv(result.jac.T @ result.jac) * variance
    except np.linalg.LinAlgError:
        covariance = np.full((len(start), len(start)), np.inf)
    return result.x, covariance


@_refuse_float_errors
def fit_bernstein(table) -> dict:
    """Eq. (1) per plate by a log-log line: ``{b: (k, n)}``."""
    b, z, p = _loading(table)
    fits = {}
    for size in np.unique(b):
        chosen = b == size
        n, log_k = np.polyfit(np.log(z[chosen]), np.log(p[chosen]), 1)
        fits[float(size)] = (float(np.exp(log_k)), float(n))
    return fits


@_refuse_float_errors
def fit_bekker_two_plate(table) -> Fit:
    """The classical two-plate method (Section 1): log-log lines of each plate, their mean slope
    ``n``, each plate's modulus ``k_i`` at that ``n``, then ``k_i = k_c/b_i + k_phi`` solved by
    least squares over the plates (exactly, with two)."""
    b, z, p = _loading(table)
    _need_two_plates(b, "bekker")
    sizes = np.unique(b)
    n = float(np.mean([fit[1] for fit in fit_bernstein(table).values()]))
    moduli = np.array([np.exp(np.mean(np.log(p[b == s]) - n * np.log(z[b == s]))) for s in sizes])
    design = np.column_stack([1.0 / sizes, np.ones_like(sizes)])
    (k_c, k_phi), *_ = np.linalg.lstsq(design, moduli, rcond=None)
    r2, rmse = _quality(bekker_pressure(z, k_c, k_phi, n, b), p)
    nan = float("nan")
    return Fit("bekker (two-plate)", {"k_c": k_c, "k_phi": k_phi, "n": n},
               {"k_c": nan, "k_phi": nan, "n": nan},
               {"k_c": "N/m^(n+1)", "k_phi": "N/m^(n+2)", "n": "-"}, r2, rmse)


@_refuse_float_errors
def fit_bekker(table) -> Fit:
    """Eq. (2) by nonlinear least squares on every loading reading (log pressure)."""
    b, z, p = _loading(table)
    start = fit_bekker_two_plate(table)
    theta0 = [start.values["k_c"], start.values["k_phi"], start.values["n"]]
    scale = abs(theta0[1]) + abs(theta0[0]) / b.min()

    def pressure(theta, b, z):
        k_c, k_phi, n = theta[0] * scale, theta[1] * scale, theta[2]
        return np.maximum(bekker_pressure(z, k_c, k_phi, n, b), 1e-300)

    theta, covariance = _least_squares(pressure, [theta0[0] / scale, theta0[1] / scale,
                                                  theta0[2]], b, z, p)
    factors = np.array([scale, scale, 1.0])
    values = theta * factors
    if RULES["n"].broken([values[2]])[0]:
        raise SoftfallInputError(
            f"plate-test data: Bekker's n fitted to these readings is {values[2]:.4g}; a soil "
            f"set's n must be {RULES['n'].describe()} (pressure rising with sinkage, no faster "
            "than sinkage^4)")
    covariance = covariance * np.outer(factors, factors)
    errors = np.sqrt(np.diag(covariance))
    correlation = _correlation(covariance)
    r2, rmse = _quality(bekker_pressure(z, *values[:2], values[2], b), p)
    fit = Fit("bekker", dict(zip(("k_c", "k_phi", "n"), values.tolist(), strict=True)),
              dict(zip(("k_c", "k_phi", "n"), errors.tolist(), strict=True)),
              {"k_c": "N/m^(n+1)", "k_phi": "N/m^(n+2)", "n": "-"}, r2, rmse,
              correlation=correlation, covariance=covariance)
    if abs(correlation) > CORRELATION_LIMIT:
        fit.warnings.append(
            f"k_c and k_phi are poorly identified (correlation {correlation:+.4f}): the plate "
            f"sizes {', '.join(f'{s:g}' for s in np.unique(b))} m are too close; the paper "
            "advises plates of very different size")
    return fit


def _correlation(covariance) -> float:
    """The correlation of the first two estimates; NaN where their errors are 0 (an exact fit)
    or infinite (a singular Jacobian)."""
    errors = np.sqrt(np.diag(covariance)[:2])
    if not np.all(np.isfinite(errors) & (errors > 0)):
        return float("nan")
    return float(covariance[0, 1] / (errors[0] * errors[1]))


@_refuse_float_errors
def fit_upadhyaya(table) -> Fit:
    """Eq. (3) by nonlinear least squares: ``k_1`` [Pa], ``k_2`` [Pa/m], ``n``."""
    b, z, p = _loading(table)
    _need_two_plates(b, "upadhyaya")
    bekker = fit_bekker(table)
    n = bekker.values["n"]
    b_ref = float(np.median(b))
    k_1 = bekker.values["k_c"] * b_ref ** (n - 1)
    k_2 = bekker.values["k_phi"] * b_ref ** (n - 1)
    scale = abs(k_1) + abs(k_2) * b_ref

    def pressure(theta, b, z):
        return np.maximum(upadhyaya_pressure(z, theta[0] * scale, theta[1] * scale / b_ref,
                                             theta[2], b), 1e-300)

    theta, covariance = _least_squares(pressure, [k_1 / scale, k_2 * b_ref / scale, n], b, z, p)
    factors = np.array([scale, scale / b_ref, 1.0])
    values, errors = theta * factors, np.sqrt(np.diag(covariance)) * factors
    r2, rmse = _quality(upadhyaya_pressure(z, values[0], values[1], values[2], b), p)
    return Fit("upadhyaya", dict(zip(("k_1", "k_2", "n"), values.tolist(), strict=True)),
               dict(zip(("k_1", "k_2", "n"), errors.tolist(), strict=True)),
               {"k_1": "Pa", "k_2": "Pa/m", "n": "-"}, r2, rmse)


def fit_reece(table, cohesion: float, unit_weight: float) -> Fit:
    """Eq. (4) from Upadhyaya's constants by Eq. (5): ``k'_c = k_1/c``, ``k'_phi = k_2/gamma``."""
    if not cohesion > 0 or not unit_weight > 0:
        raise SoftfallInputError(f"model 'reece' needs cohesion > 0 and unit weight > 0 (got "
                                 f"{cohesion!r} Pa, {unit_weight!r} N/m^3)")
    upadhyaya = fit_upadhyaya(table)
    values = {"k_c_prime": upadhyaya.values["k_1"] / cohesion,
              "k_phi_prime": upadhyaya.values["k_2"] / unit_weight, "n": upadhyaya.values["n"]}
    errors = {"k_c_prime": upadhyaya.errors["k_1"] / cohesion,
              "k_phi_prime": upadhyaya.errors["k_2"] / unit_weight, "n": upadhyaya.errors["n"]}
    return Fit("reece", values, errors, {"k_c_prime": "-", "k_phi_prime": "-", "n": "-"},
               upadhyaya.r_squared, upadhyaya.rmse)


@_refuse_float_errors
def fit_wong(table, resamples: int = 400, seed: int = 0) -> Fit:
    """Eq. (8) from the unloading branches: each branch's slope ``k_A`` (p against z, Eq. 7) at
    its starting sinkage ``z_A``, then ``k_A = k_0 + k_uA z_A`` with ``k_0, k_uA >= 0``.

    Standard errors by bootstrap over the readings of each branch (`resamples` draws): with a
    few branches the residual of the line through them says little about the slopes' noise.
    """
    unloading = table[(table["branch"] == "unloading") & (table["pressure"] > 0)]
    loading = table[table["branch"] == "loading"]
    branches = []
    for (b, cycle), group in unloading.groupby(["b", "cycle"]):
        reached = loading[(loading["b"] == b) & (loading["cycle"] <= cycle)]["sinkage"]
        if group["sinkage"].nunique() >= 2 and len(reached):  # a slope, and z_A: the deepest
            branches.append((reached.max(), group["sinkage"].to_numpy(),
                             group["pressure"].to_numpy()))
    if len(branches) < 2 or len({round(z, 12) for z, _, _ in branches}) < 2:
        raise SoftfallInputError("model 'wong' needs two or more unloading branches starting at "
                                 "different sinkages (rows with branch = 'unloading')")
    z_a = np.array([z for z, _, _ in branches])
    design = np.column_stack([np.ones_like(z_a), z_a])

    def solve(pick):  # non-negative least squares keeps k_0, k_uA >= 0
        slopes = np.array([np.polyfit(z[index], p[index], 1)[0]
                           for (_, z, p), index in zip(branches, pick, strict=True)])
        return nnls(design, slopes)[0], slopes

    rng = np.random.default_rng(seed)

    def resample(z):  # readings drawn with replacement, at two sinkages or more (a slope)
        while True:
            pick = rng.integers(0, len(z), len(z))
            if np.ptp(z[pick]) > 0:
                return pick

    values, slopes = solve([np.arange(len(z)) for _, z, _ in branches])
    draws = np.array([solve([resample(z) for _, z, _ in branches])[0]
                      for _ in range(resamples)])
    errors = draws.std(axis=0, ddof=1)
    r2, rmse = _quality(design @ values, slopes)
    return Fit("wong", {"k_0": values[0], "k_uA": values[1]},
               {"k_0": errors[0], "k_uA": errors[1]}, {"k_0": "N/m^3", "k_uA": "N/m^4"}, r2,
               rmse, rmse_unit="Pa/m")


def soil_file_text(bekker: Fit, source: str, cohesion: float, wong: Fit | None = None,
                   name: str = "fitted") -> str:
    """A soil parameter-set file (TOML) that scenarios accept (``[soil] file = ...``)."""
    soil = {"description": "Bekker parameters fitted to plate-sinkage tests",
            "n [-]": float(bekker.values["n"]), "k_c [N/m^(n+1)]": float(bekker.values["k_c"]),
            "k_phi [N/m^(n+2)]": float(bekker.values["k_phi"]),
            "cohesion [Pa]": float(cohesion)}
    if wong is not None:
        soil.update({"wong_k0 [N/m^3]": float(wong.values["k_0"]),
                     "wong_kuA [N/m^4]": float(wong.values["k_uA"])})
    return tomli_w.dumps({"source": f"fitted by softfall fit from {source}", name: soil})


def covariance_table(fit: Fit) -> pd.DataFrame:
    """The estimates of `fit` and their covariance (SI), one row per parameter: ``parameter``,
    ``unit``, ``value`` and a column per parameter. ``softfall uq`` samples a fitted soil from
    it (``soil = { fit = ".../soil.toml" }``)."""
    names = list(fit.values)
    table = pd.DataFrame(fit.covariance, columns=names)
    table.insert(0, "value", [fit.values[name] for name in names])
    table.insert(0, "unit", [fit.units[name] for name in names])
    table.insert(0, "parameter", names)
    return table


# --- synthetic tests --------------------------------------------------------------------------


def synthetic_plate_tests(soil, plate_sizes=(0.05, 0.2), shape="rectangular", max_sinkage=0.05,
                          points=20, noise=0.03, seed=0, unload_at=()) -> pd.DataFrame:
    """Plate-sinkage readings of `soil` (a :class:`softfall.Soil`) with relative noise.

    Each plate is loaded along Eq. (2) to `max_sinkage`, with `points` readings; at each sinkage
    of `unload_at` it is unloaded along Wong's line (Eqs. 7-8) to zero pressure and reloaded
    (needs the soil's ``wong_k0``, ``wong_kuA``). Pressures carry lognormal noise of relative
    size `noise`. Returns the columns :func:`read_plate_tests` expects.
    """
    for turn in unload_at:
        if not 0 < turn < max_sinkage:
            raise SoftfallInputError(f"unload_at = {turn!r} m: must be in (0, {max_sinkage:g}) m,"
                                     " below the test's depth")
        if not wong_unloading_modulus(turn, soil.wong_k0, soil.wong_kuA) > 0:
            raise SoftfallInputError(
                f"wong_k0 = {soil.wong_k0!r}, wong_kuA = {soil.wong_kuA!r}: Wong's k_A = k_0 + "
                f"k_uA z_A must be > 0 at z_A = {turn:g} m")
    rng = np.random.default_rng(seed)
    rows = []
    for size in plate_sizes:
        b = size / 2 if shape == "circular" else size
        turns = sorted(unload_at) + [max_sinkage]
        start, cycle = 0.0, 1
        for turn in turns:
            loading = np.linspace(start, turn, points + 1)[1:]
            for z in loading:
                rows.append((size, shape, z, bekker_pressure(z, soil.k_c, soil.k_phi, soil.n, b),
                             "loading", cycle))
            if turn < max_sinkage:
                p_a = bekker_pressure(turn, soil.k_c, soil.k_phi, soil.n, b)
                k_a = wong_unloading_modulus(turn, soil.wong_k0, soil.wong_kuA)
                z_r = max(turn - p_a / k_a, 0.0)
                for z in np.linspace(turn, z_r, points // 2 + 2)[1:-1]:
                    rows.append((size, shape, z, p_a - k_a * (turn - z), "unloading", cycle))
                cycle += 1
            start = turn
    frame = pd.DataFrame(rows, columns=["plate_size [m]", "plate_shape", "sinkage [m]",
                                        "pressure [Pa]", "branch", "cycle"])
    frame["pressure [Pa]"] *= np.exp(noise * rng.standard_normal(len(frame)))
    return frame


def plot_fits(table, bekker: Fit):
    """Data, the Bekker fit and its relative residuals, one column per plate."""
    from matplotlib.figure import Figure

    sizes = np.unique(table["b"])
    figure = Figure(figsize=(4.2 * len(sizes), 6.0), layout="constrained")
    panels = figure.subplots(2, len(sizes), squeeze=False, height_ratios=[3, 1])
    k_c, k_phi, n = (bekker.values[k] for k in ("k_c", "k_phi", "n"))
    for column, size in enumerate(sizes):
        plate = table[table["b"] == size]
        top, bottom = panels[0, column], panels[1, column]
        for branch, marker in (("loading", "o"), ("unloading", "x")):
            chosen = plate[plate["branch"] == branch]
            if len(chosen):
                top.plot(chosen["sinkage"] * 1e3, chosen["pressure"] / 1e3, marker, ms=4,
                         ls="none", label=f"{branch} readings")
        curve = np.linspace(0, plate["sinkage"].max(), 200)
        top.plot(curve * 1e3, bekker_pressure(curve, k_c, k_phi, n, size) / 1e3, "k-",
                 label="Bekker fit, Eq. (2)")
        top.set(title=f"plate b = {size * 1e3:g} mm", xlabel="sinkage [mm]",
                ylabel="pressure [kPa]")
        top.legend(fontsize=8)
        loading = plate[(plate["branch"] == "loading") & (plate["sinkage"] > 0)]
        model = bekker_pressure(loading["sinkage"], k_c, k_phi, n, size)
        bottom.plot(loading["sinkage"] * 1e3, 100 * (loading["pressure"] / model - 1), "o",
                    ms=3)
        bottom.axhline(0, color="k", lw=0.8)
        bottom.set(xlabel="sinkage [mm]", ylabel="residual [%]")
    return figure


MODELS = ("bekker", "upadhyaya", "reece", "wong")


def fit_all(table, models, cohesion=0.0, unit_weight=0.0) -> dict[str, Fit]:
    """The fits named in `models` (any of :data:`MODELS`), Bekker always included."""
    fits = {"bekker (two-plate)": fit_bekker_two_plate(table), "bekker": fit_bekker(table)}
    if "upadhyaya" in models:
        fits["upadhyaya"] = fit_upadhyaya(table)
    if "reece" in models:
        fits["reece"] = fit_reece(table, cohesion, unit_weight)
    if "wong" in models:
        fits["wong"] = fit_wong(table)
    return fits
