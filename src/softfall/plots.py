"""Figures of the paper and beyond, each returned with the data drawn in it.

Every function returns ``(Figure, DataFrame)``; figures are built on ``matplotlib.figure.Figure``
(no pyplot state), so they render anywhere, headless included. Axes show units; displacements
are drawn downward-positive, as the model counts them (MODEL.md).
"""

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .pressure_sinkage import bekker_pressure, wong_repetitive_pressure, wong_unloading_modulus
from .soil_change import DENSITY_LAW_RANGE, density_law_moduli

CASE_STYLE = {"constant": dict(color="tab:blue"), "changing": dict(color="tab:red")}
POINT_MARKERS = {1: ("o", "1 touch"), 2: ("s", "2 deepest"), 3: ("^", "3 lift-off"),
                 4: ("v", "4 apex")}


def _figure(width=7.0, height=4.2, **subplots):
    figure = Figure(figsize=(width, height), layout="constrained")
    return figure, figure.subplots(**subplots)


def pressure_sinkage_curves(soils: dict, plate_width: float, max_sinkage: float = 0.1):
    """Fig. 1: Bekker pressure (Eq. 2) against sinkage for each soil, at one plate width."""
    sinkage = np.linspace(0.0, max_sinkage, 201)
    data = {"sinkage [m]": sinkage}
    figure, axes = _figure()
    for name, soil in soils.items():
        pressure = bekker_pressure(sinkage, soil.k_c, soil.k_phi, soil.n, plate_width)
        data[f"{name} pressure [Pa]"] = pressure
        axes.plot(sinkage * 1e3, pressure / 1e3, label=f"{name} (n = {soil.n:g})")
    axes.set(xlabel="sinkage z [mm]", ylabel="pressure p [kPa]",
             title=f"Fig. 1: pressure-sinkage curves, Eq. (2), plate width b = {plate_width:g} m")
    axes.legend()
    axes.grid(alpha=0.3)
    return figure, pd.DataFrame(data)


def unloading_stiffness(k_0: float, k_ua: float, max_sinkage: float, note: str):
    """Fig. 3: Wong's unloading stiffness ``k_A = k_0 + k_uA z_A`` (Eq. 8)."""
    z_a = np.linspace(0.0, max_sinkage, 101)
    k_a = wong_unloading_modulus(z_a, k_0, k_ua)
    figure, axes = _figure()
    axes.plot(z_a * 1e3, k_a / 1e6, color="tab:purple")
    axes.set(xlabel="sinkage where unloading starts z_A [mm]",
             ylabel="unloading stiffness k_A [MN/m^3]",
             title=f"Fig. 3: k_A = k_0 + k_uA z_A, Eq. (8) ({note})")
    axes.grid(alpha=0.3)
    return figure, pd.DataFrame({"z_A [m]": z_a, "k_A [Pa/m]": k_a})


def loading_cycle(soil, plate_width: float, turning_points, note: str):
    """Fig. 4: loading, unloading and reloading of a plate (Eqs. 7-8) through `turning_points`.

    `turning_points` are sinkages [m] where the load reverses: deeper ones are virgin loading,
    shallower ones unloading (at most to the residual sinkage ``z_r``).
    """
    args = (soil.k_c, soil.k_phi, soil.n, plate_width, soil.wong_k0, soil.wong_kuA)
    z, z_a, path = 0.0, 0.0, []
    for target in turning_points:
        if target > z:  # loading: elastic up to z_A, virgin beyond
            stretch = np.linspace(z, target, 120)
        else:
            p_a = bekker_pressure(z_a, soil.k_c, soil.k_phi, soil.n, plate_width)
            z_r = max(z_a - p_a / wong_unloading_modulus(z_a, soil.wong_k0, soil.wong_kuA), 0.0)
            stretch = np.linspace(z, max(target, z_r), 120)
        for point in stretch:
            z_a = max(z_a, point)
            path.append((point, float(wong_repetitive_pressure(point, z_a, *args)), z_a))
        z = stretch[-1]
    frame = pd.DataFrame(path, columns=["sinkage [m]", "pressure [Pa]", "z_A [m]"])
    virgin = np.linspace(0, max(turning_points), 200)
    figure, axes = _figure()
    axes.plot(virgin * 1e3, bekker_pressure(virgin, soil.k_c, soil.k_phi, soil.n, plate_width)
              / 1e3, color="0.7", lw=4, label="virgin curve, Eq. (2)")
    axes.plot(frame["sinkage [m]"] * 1e3, frame["pressure [Pa]"] / 1e3, color="tab:green",
              label="loading-unloading-reloading, Eqs. (7-8)")
    axes.set(xlabel="sinkage z [mm]", ylabel="pressure p [kPa]",
             title=f"Fig. 4: repetitive loading of a {plate_width:g} m plate\n({note})")
    axes.legend()
    axes.grid(alpha=0.3)
    return figure, frame


def density_law(n: float, density_span=(1400.0, 1900.0)):
    """Fig. 6: Bekker moduli against mass density, Eqs. (13-14) with Eq. (31), for exponent n."""
    density = np.linspace(*density_span, 201)
    k_c, k_phi = density_law_moduli(density, n, warn=False)
    figure, (left, right) = _figure(width=9.0, ncols=2)
    for axes, values, label in ((left, k_c, "k_c [kN/m^(n+1)]"),
                                (right, k_phi, "k_phi [kN/m^(n+2)]")):
        axes.plot(density / 1e3, values / 1e3, color="tab:brown")
        axes.axvspan(*(np.array(DENSITY_LAW_RANGE) / 1e3), color="tab:green", alpha=0.12,
                     label="range taken as fitted")
        axes.set(xlabel="mass density [g/cm^3]", ylabel=label)
        axes.grid(alpha=0.3)
        axes.legend()
    figure.suptitle(f"Fig. 6: density law, Eqs. (13-14) and (31), n = {n:g}")
    return figure, pd.DataFrame({"density [kg/m^3]": density, "k_c [N/m^(n+1)]": k_c,
                                 "k_phi [N/m^(n+2)]": k_phi})


def k_z_per_fall(cases: dict, falls: int):
    """Fig. 8: the soil stiffness modulus k_z (Eq. 23) at each fall, one bar group per case."""
    figure, axes = _figure()
    data = {"fall": np.arange(1, falls + 1)}
    width = 0.8 / len(cases)
    for index, (name, result) in enumerate(cases.items()):
        k_z = result.falls["k_z [N/m^(n+1/2)]"].to_numpy()[:falls]
        k_z = np.pad(k_z, (0, falls - len(k_z)), constant_values=np.nan)
        data[f"{name} k_z [N/m^(n+1/2)]"] = k_z
        axes.bar(data["fall"] + (index - (len(cases) - 1) / 2) * width, k_z / 1e3, width,
                 label=f"{name} soil", **CASE_STYLE.get(name, {}))
    axes.set(xlabel="fall", ylabel="k_z [kN/m^(n+1/2)]",
             title="Fig. 8: normal-force coefficient k_z at each fall")
    axes.legend()
    axes.grid(alpha=0.3, axis="y")
    return figure, pd.DataFrame(data)


def stage_points(result) -> pd.DataFrame:
    """Points 1-4 of each fall (Section 6): touch, deepest, lift-off, flight apex."""
    rows = []
    series = result.timeseries
    for _, fall in result.falls.iterrows():
        for point, column in ((1, "touch_time [s]"), (2, "sinkage_max_time [s]"),
                              (3, "liftoff_time [s]"), (4, "flight_apex_time [s]")):
            t = fall[column]
            if np.isnan(t):
                continue
            index = int(np.argmin(np.abs(series["time [s]"].to_numpy() - t)))
            rows.append(dict(fall=int(fall["fall"]), point=point, **{"time [s]": t},
                             **{"z_us [m]": series["z_us [m]"].iloc[index]}))
    return pd.DataFrame(rows)


def displacements(result, number: int, case: str, body_offset: float):
    """Figs. 10-11: sprung-mass and wheel displacement with the stage points 1-4 of each fall.

    The sprung mass is drawn twice (Section 4): by itself, ``body_offset`` [m] above the wheel
    (standing for the spring's length), and shifted onto the wheel's curve (same origin).
    """
    series = result.timeseries
    t = series["time [s]"]
    figure, axes = _figure(width=8.0)
    axes.plot(t, (series["z_s [m]"] - body_offset) * 1e3, color="tab:gray",
              label=f"sprung mass z_s, drawn {body_offset * 1e3:g} mm above")
    axes.plot(t, series["z_s [m]"] * 1e3, color="tab:orange", ls="--",
              label="sprung mass z_s, shifted onto the wheel")
    axes.plot(t, series["z_us [m]"] * 1e3, color="tab:blue", label="wheel z_us")
    points = stage_points(result)
    for point, (marker, label) in POINT_MARKERS.items():
        chosen = points[points["point"] == point] if len(points) else points
        if len(chosen):
            axes.plot(chosen["time [s]"], chosen["z_us [m]"] * 1e3, marker, color="k",
                      ms=6, mfc="white", label=label, ls="none")
    axes.invert_yaxis()
    axes.set(xlabel="time t [s]", ylabel="displacement, downward [mm]",
             title=f"Fig. {number}: displacements, {case} soil")
    axes.legend(fontsize=8, ncols=2)
    axes.grid(alpha=0.3)
    data = series[["time [s]", "z_s [m]", "z_us [m]", "stage", "fall"]]
    return figure, data


def force_time(result, number: int, case: str):
    """Figs. 12-13: soil force on the wheel against time."""
    series = result.timeseries
    figure, axes = _figure(width=8.0)
    axes.plot(series["time [s]"], series["soil_force [N]"], color="tab:red", lw=1,
              label="reaction holding the wheel (dwell), 0 in flight")
    sinking = series["stage"] == "sinkage"
    axes.plot(series["time [s]"].where(sinking), series["soil_force [N]"].where(sinking),
              color="tab:red", lw=2.5, label="sinkage stage")
    axes.set(xlabel="time t [s]", ylabel="soil force F [N]",
             title=f"Fig. {number}: soil force on the wheel, {case} soil")
    axes.legend()
    axes.grid(alpha=0.3)
    return figure, series[["time [s]", "soil_force [N]", "stage", "fall"]]


def force_sinkage(result, number: int, case: str):
    """Figs. 14-15: soil force against sinkage while sinking, the work (area) shaded."""
    series = result.timeseries
    sinking = series[series["stage"] == "sinkage"]
    figure, axes = _figure()
    for fall, group in sinking.groupby("fall"):
        s, f = group["sinkage [m]"] * 1e3, group["soil_force [N]"]
        line, = axes.plot(s, f, label=f"fall {fall}")
        axes.fill_between(s, f, alpha=0.15, color=line.get_color())
    axes.set(xlabel="sinkage s [mm]", ylabel="soil force F [N]",
             title=f"Fig. {number}: force against sinkage, {case} soil (area = work)")
    axes.legend(fontsize=8)
    axes.grid(alpha=0.3)
    return figure, sinking[["fall", "sinkage [m]", "soil_force [N]"]]


def per_fall_comparison(results: dict, columns: dict, title: str):
    """Per-fall quantities of several runs side by side: one panel per quantity."""
    figure, panels = _figure(width=4.0 * len(columns), height=3.8, ncols=len(columns))
    rows = []
    for name, result in results.items():
        for _, fall in result.falls.iterrows():
            rows.append({"run": name, "fall": int(fall["fall"]),
                         **{column: fall[column] for column in columns}})
        for axes, (column, (label, factor)) in zip(panels, columns.items(), strict=True):
            axes.plot(result.falls["fall"], result.falls[column] * factor, "o-", label=name)
            axes.set(xlabel="fall", ylabel=label)
    for axes in panels:
        axes.grid(alpha=0.3)
    panels[0].legend(fontsize=8)
    figure.suptitle(title)
    return figure, pd.DataFrame(rows)


def sensitivity_heatmap(grid: pd.DataFrame, value: str, title: str):
    """Heatmaps of `value` [-] over drop height and gravity, one panel per soil-change law."""
    laws = list(dict.fromkeys(grid["soil change"]))
    figure, panels = _figure(width=5.0 * len(laws), height=4.0, ncols=len(laws), squeeze=False)
    maximum = float(grid[value].max()) * 100
    for axes, law in zip(panels[0], laws, strict=True):
        table = grid[grid["soil change"] == law].pivot(
            index="gravity [m/s^2]", columns="drop_height [m]", values=value)
        image = axes.imshow(table.to_numpy() * 100, origin="lower", cmap="viridis",
                            aspect="auto", vmin=0, vmax=maximum)
        axes.set_xticks(range(len(table.columns)), [f"{h:g}" for h in table.columns])
        axes.set_yticks(range(len(table.index)), [f"{g:g}" for g in table.index])
        for (row, column), number in np.ndenumerate(table.to_numpy() * 100):
            axes.text(column, row, f"{number:.1f} %", ha="center", va="center", color="w")
        axes.set(xlabel="drop height [m]", ylabel="gravity [m/s^2]",
                 title=f"soil change '{law}'")
    figure.colorbar(image, ax=panels[0].tolist(), label="[%]")
    figure.suptitle(title)
    return figure, grid
