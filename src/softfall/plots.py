"""Figures of the paper and beyond, each returned with the data drawn in it.

Every function returns ``(Figure, DataFrame)``; figures are built on ``matplotlib.figure.Figure``
(no pyplot state), so they render anywhere, headless included. Axes show units; displacements
are drawn downward-positive, as the model counts them (docs/model.md).
"""

import numpy as np
import pandas as pd
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure

from .pressure_sinkage import bekker_pressure, wong_repetitive_pressure, wong_unloading_modulus
from .soil_change import DENSITY_LAW_RANGE, density_law_moduli, multipass_factor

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
             title=f"Fig. 3: k_A = k_0 + k_uA z_A, Eq. (8)\n{note}")
    axes.grid(alpha=0.3)
    return figure, pd.DataFrame({"z_A [m]": z_a, "k_A [Pa/m]": k_a})


def wong_path(soil, plate_width: float, turning_points) -> pd.DataFrame:
    """A plate's pressure along loading and unloading (Eqs. 7-8) through `turning_points`.

    `turning_points` are sinkages [m] where the load reverses: deeper ones are virgin loading,
    shallower ones unloading (at most to the residual sinkage ``z_r``, where the pressure is 0).
    """
    args = (soil.k_c, soil.k_phi, soil.n, plate_width, soil.wong_k0, soil.wong_kuA)
    z, z_a, path = 0.0, 0.0, []
    for target in turning_points:
        if target > z:  # loading: elastic up to z_A, virgin beyond
            stretch = np.linspace(z, target, 120)
        else:
            stretch = np.linspace(z, max(target, residual_sinkage(soil, plate_width, z_a)), 120)
        for point in stretch:
            z_a = max(z_a, point)
            path.append((point, float(wong_repetitive_pressure(point, z_a, *args)), z_a))
        z = stretch[-1]
    return pd.DataFrame(path, columns=["sinkage [m]", "pressure [Pa]", "z_A [m]"])


def residual_sinkage(soil, plate_width: float, z_a: float) -> float:
    """Wong's ``z_r = z_A - p_A / k_A``: where unloading from ``z_A`` reaches zero pressure."""
    p_a = bekker_pressure(z_a, soil.k_c, soil.k_phi, soil.n, plate_width)
    return max(z_a - p_a / wong_unloading_modulus(z_a, soil.wong_k0, soil.wong_kuA), 0.0)


def _virgin(axes, soil, plate_width, deepest):
    virgin = np.linspace(0, deepest, 200)
    axes.plot(virgin * 1e3, bekker_pressure(virgin, soil.k_c, soil.k_phi, soil.n, plate_width)
              / 1e3, color="0.75", lw=5, label="virgin curve, Eq. (2)")


def repetitive_loading(soil, plate_width: float, cycles, note: str):
    """Fig. 2: the soil's response to repeated loading and unloading (Eqs. 7-8): each cycle
    loads to a new depth, unloads to zero pressure and reloads along the elastic line."""
    turning_points = [z for deepest in cycles for z in (deepest, 0.0)]
    frame = wong_path(soil, plate_width, turning_points)
    figure, axes = _figure()
    _virgin(axes, soil, plate_width, max(cycles))
    axes.plot(frame["sinkage [m]"] * 1e3, frame["pressure [Pa]"] / 1e3, color="tab:green",
              label=f"{len(cycles)} loading-unloading cycles, Eqs. (7-8)")
    axes.set(xlabel="sinkage z [mm]", ylabel="pressure p [kPa]",
             title=f"Fig. 2: response to repetitive loading, {soil.name} (n = {soil.n:g}), "
                   f"{plate_width:g} m plate\n{note}")
    axes.legend()
    axes.grid(alpha=0.3)
    return figure, frame


def loading_cycle(soil, plate_width: float, z_a: float, note: str):
    """Fig. 4: one loading (O to A), unloading (A to B), reloading (B to A) and further loading
    (A to C), with the text's residual sinkage ``z_r``, elastic rebound ``e_1 = z_A - z_r`` and
    plastic part ``p_1 = z_r`` marked."""
    deeper = 1.5 * z_a
    frame = wong_path(soil, plate_width, [z_a, 0.0, deeper])
    z_r = residual_sinkage(soil, plate_width, z_a)
    pressure = lambda z: float(bekker_pressure(z, soil.k_c, soil.k_phi, soil.n,  # noqa: E731
                                               plate_width)) / 1e3
    figure, axes = _figure()
    _virgin(axes, soil, plate_width, deeper)
    axes.plot(frame["sinkage [m]"] * 1e3, frame["pressure [Pa]"] / 1e3, color="tab:green",
              label="loading-unloading-reloading, Eqs. (7-8)")
    points = {"O": (0.0, 0.0), "A": (z_a, pressure(z_a)), "B": (z_r, 0.0),
              "C": (deeper, pressure(deeper))}
    for name, (z, p) in points.items():
        axes.plot(z * 1e3, p, "o", color="k", mfc="white", zorder=3)
        axes.annotate(name, (z * 1e3, p), (-14, 6), textcoords="offset points", fontsize=12)
    top = pressure(deeper)
    for z, label in ((z_a, "z_A"), (z_r, "z_r")):
        axes.axvline(z * 1e3, color="0.5", ls=":", lw=1)
        axes.text(z * 1e3, -0.09 * top, label, ha="center", fontsize=10)
    for start, end, label, height in ((0.0, z_r, "p_1 = z_r (plastic)", 0.08),
                                      (z_r, z_a, "e_1 = z_A - z_r", 0.16)):
        axes.annotate("", (end * 1e3, height * top), (start * 1e3, height * top),
                      arrowprops=dict(arrowstyle="<|-|>", color="tab:purple"))
        axes.text((start + end) / 2 * 1e3, (height + 0.015) * top, label, ha="center",
                  color="tab:purple", fontsize=9)
    axes.set(xlabel="sinkage z [mm]", ylabel="pressure p [kPa]", ylim=(-0.14 * top, 1.08 * top),
             title=f"Fig. 4: loading, unloading and reloading, {soil.name} (n = {soil.n:g}), "
                   f"{plate_width:g} m plate\n{note}")
    axes.legend(loc="upper left")
    axes.grid(alpha=0.3)
    marks = pd.DataFrame([(name, z, p * 1e3) for name, (z, p) in points.items()]
                         + [("z_r", z_r, 0.0), ("e_1", z_a - z_r, float("nan")),
                            ("p_1", z_r, float("nan"))],
                         columns=["point", "sinkage [m]", "pressure [Pa]"])
    return figure, pd.concat([frame.assign(point=""), marks], ignore_index=True)


def soil_over_passes(soil, passes: int, slips, density: float):
    """Fig. 5: density and cohesion after each pass, Eqs. (9-10), at several slips ``i_p``;
    ``i_p = 0`` (a falling wheel) is Eqs. (11-12) and Table 3."""
    previous = np.arange(0, passes + 1)
    figure, (left, right) = _figure(width=9.0, ncols=2)
    data = {"previous passes n_p": previous}
    for slip in slips:
        factor = multipass_factor(previous, slip, soil.multipass_k1, soil.multipass_k2,
                                  soil.multipass_k3)
        data[f"factor at slip {slip:g} [-]"] = factor
        style = dict(marker="o", label=f"slip i_p = {slip:g}" + (" (Eqs. 11-12)" if slip == 0
                                                                   else ""))
        left.plot(previous, density * factor / 1e3, **style)
        right.plot(previous, soil.cohesion * factor, **style)
    left.set(xlabel="previous passes n_p", ylabel="mass density [g/cm^3]")
    right.set(xlabel="previous passes n_p", ylabel="cohesion c [Pa]")
    for axes in (left, right):
        axes.grid(alpha=0.3)
        axes.legend(fontsize=8)
    figure.suptitle(f"Fig. 5: soil properties over passes, Eqs. (9-10), k_1 = "
                    f"{soil.multipass_k1:g}, k_2 = {soil.multipass_k2:g}, k_3 = "
                    f"{soil.multipass_k3:g}")
    return figure, pd.DataFrame(data)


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


def k_z_per_fall(cases: dict, falls: int, extrapolated: dict | None = None):
    """Fig. 8: the soil stiffness modulus k_z (Eq. 23) at each fall, one bar group per case.

    `extrapolated` maps a case to the falls whose moduli the density law extrapolates; their
    bars are hatched and say so in the legend."""
    figure, axes = _figure()
    data = {"fall": np.arange(1, falls + 1)}
    width = 0.8 / len(cases)
    extrapolated = extrapolated or {}
    for index, (name, result) in enumerate(cases.items()):
        k_z = result.falls["k_z [N/m^(n+1/2)]"].to_numpy()[:falls]
        k_z = np.pad(k_z, (0, falls - len(k_z)), constant_values=np.nan)
        data[f"{name} k_z [N/m^(n+1/2)]"] = k_z
        flagged = np.isin(data["fall"], list(extrapolated.get(name, ())))
        data[f"{name} extrapolated"] = flagged
        bars = axes.bar(data["fall"] + (index - (len(cases) - 1) / 2) * width, k_z / 1e3, width,
                        label=f"{name} soil", **CASE_STYLE.get(name, {}))
        for bar, hatched in zip(bars, flagged, strict=True):
            if hatched:
                bar.set(hatch="//", edgecolor="k", alpha=0.55)
    if any(extrapolated.values()):
        axes.bar([np.nan], [np.nan], color="white", hatch="//", edgecolor="k",
                 label="density outside the law's range: extrapolated")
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
    """Figs. 12-13: the soil's normal force against time, drawn as the paper does: the force of
    the sinkage stage, zero in dwell and flight. The reaction that holds the wheel at rest in
    dwell (the load it puts on the soil) is drawn apart, thin and dotted."""
    series = result.timeseries
    sinking = series["stage"].isin(["sinkage", "elastic"])
    normal = series["soil_force [N]"].where(sinking, 0.0)
    holding = series["soil_force [N]"].where(series["stage"] == "dwell")
    figure, axes = _figure(width=8.0)
    axes.plot(series["time [s]"], normal, color="tab:red", lw=1.6,
              label="normal force of the soil (0 in dwell and flight, as in the paper)")
    axes.plot(series["time [s]"], holding, color="0.45", lw=0.9, ls=":",
              label="reaction holding the wheel at rest in dwell (not the paper's curve)")
    axes.set(xlabel="time t [s]", ylabel="soil force F [N]",
             title=f"Fig. {number}: normal force on the wheel, {case} soil")
    axes.legend(fontsize=8)
    axes.grid(alpha=0.3)
    data = series[["time [s]", "stage", "fall"]].assign(
        **{"normal_force [N]": normal, "holding_reaction [N]": holding})
    return figure, data


def force_sinkage(result, number: int, case: str):
    """Figs. 14-15: soil force against sinkage while sinking, the work (area) shaded.

    Each fall's area is filled in its line's colour, opaque and lightened, drawn from the
    largest area to the smallest so that every visible patch has exactly one fall's colour."""
    series = result.timeseries
    sinking = series[series["stage"] == "sinkage"]
    figure, axes = _figure()
    groups = list(sinking.groupby("fall"))
    colours = {}
    for index, (fall, group) in enumerate(groups):
        colours[fall] = f"C{index % 10}"
        axes.plot(group["sinkage [m]"] * 1e3, group["soil_force [N]"], color=colours[fall],
                  label=f"fall {fall}", zorder=3)
    by_area = sorted(groups, key=lambda item: -item[1]["sinkage [m]"].max())
    for fall, group in by_area:
        fill = tuple(0.35 * np.array(to_rgb(colours[fall])) + 0.65)  # mixed with white
        axes.fill_between(group["sinkage [m]"] * 1e3, group["soil_force [N]"], color=fill,
                          zorder=1, lw=0)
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


def scm_depth(traces: dict):
    """The wheel's depth against time, Chrono SCM beside softfall, one panel per SCM run.

    `traces` maps a run to ``{"description": str, model: (time [s], depth [m]), ...}``, SCM's
    trace under ``"Chrono SCM"``."""
    figure, panels = _figure(width=10.0, height=4.2, ncols=len(traces), squeeze=False)
    rows = []
    for axes, (run, models) in zip(panels[0], traces.items(), strict=True):
        for index, (model, trace) in enumerate((k, v) for k, v in models.items()
                                               if k != "description"):
            time, depth = trace
            style = (dict(color="0.55", lw=4, alpha=0.7) if model == "Chrono SCM"
                     else dict(color=f"C{index}", lw=1.3, ls="-" if index == 1 else "--"))
            axes.plot(time, depth * 1e3, label=model, **style)
            rows += [{"run": run, "model": model, "time [s]": t, "depth [m]": d}
                     for t, d in zip(time, depth, strict=True)]
        axes.invert_yaxis()
        axes.set(xlabel="time t [s]", ylabel="wheel's depth below the surface [mm]",
                 title=f"{run}: {models['description']}")
        axes.grid(alpha=0.3)
        axes.legend(fontsize=8)
    figure.suptitle("Validation: the wheel's depth, Chrono SCM and softfall")
    return figure, pd.DataFrame(rows)
