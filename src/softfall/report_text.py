"""What the paper report says: its sections, their text, tables, figure captions and the
warnings that belong beside each, built from a finished study (:mod:`softfall.report`)."""

import numpy as np
import pandas as pd

from .claims import CHECKS, HARDER, NEGLIGIBLE, SOFTER
from .page import Image, Section, Table
from .scenario import Scenario
from .soil_change import (
    DENSITY_LAW_RANGE,
    STANDARD_GRAVITY,
    density_law_moduli,
    density_law_units,
    multipass_factor,
)
from .soils import builtin_soils
from .validation import MATCHING, SCM_RUNS, STIFF_LINK
from .wheel_force import TRIANGLE_FACTOR

#: The density span of Fig. 6 [kg/m^3].
FIGURE_6_SPAN = (1400.0, 1900.0)


def regenerate_tables(scenario: Scenario) -> dict[str, pd.DataFrame]:
    """Tables 1-3 from the shipped data and Eqs. (11-12), in the paper's units."""
    sets = builtin_soils()
    table_1 = pd.DataFrame([{
        "terrain": name, "moisture [%]": 100 * (soil.moisture or 0.0), "n [-]": soil.n,
        "k_c [kN/m^(n+1)]": soil.k_c / 1e3, "k_phi [kN/m^(n+2)]": soil.k_phi / 1e3,
        "c [kPa]": soil.cohesion / 1e3, "phi [deg]": soil.friction_angle,
    } for name, soil in sets.items() if "Table 1" in soil.source])
    lunar = sets["table2-lunar"]
    table_2 = pd.DataFrame([{
        "set": name, "n [-]": soil.n, "c [Pa]": soil.cohesion, "phi [deg]": soil.friction_angle,
        "k_c [kN/m^(n+1)]": soil.k_c / 1e3, "k_phi [kN/m^(n+2)]": soil.k_phi / 1e3,
        "k_1 [-]": soil.multipass_k1, "k_2 [-]": soil.multipass_k2, "k_3 [-]": soil.multipass_k3,
    } for name, soil in sets.items() if "Table 2" in soil.source])
    passes = np.arange(1, 6)
    table_3 = pd.DataFrame({
        "n_p previous passes": passes,
        "relative change [%]": np.round(100 * (multipass_factor(
            passes, 0.0, lunar.multipass_k1, lunar.multipass_k2, lunar.multipass_k3) - 1), 2),
    })
    return {"Table 1": table_1, "Table 2": table_2, "Table 3": table_3}



def rest_times(result) -> pd.DataFrame:
    """Per fall: the time the wheel spends at rest (the sum of its stops, which the time series
    bounds exactly: its samples include every stage boundary) and the number of stops."""
    series = result.timeseries
    time, stage, fall = (series[c].to_numpy() for c in ("time [s]", "stage", "fall"))
    resting = stage == "dwell"
    starts = np.flatnonzero(resting & ~np.r_[False, resting[:-1]])
    rows = {}
    for start in starts:
        end = start
        while end + 1 < len(time) and resting[end + 1]:
            end += 1
        stop = time[end + 1] if end + 1 < len(time) else time[end]
        total, count = rows.get(fall[start], (0.0, 0))
        rows[fall[start]] = (total + stop - time[start], count + 1)
    return pd.DataFrame([{"fall": f, "rest [s]": t, "stops": c} for f, (t, c) in rows.items()])


def per_fall_table(cases: dict) -> pd.DataFrame:
    """The paper's stage boundaries and quantities per fall, for each case, in ms and mm."""
    rows = []
    low, high = DENSITY_LAW_RANGE
    for name, result in cases.items():
        rest = rest_times(result).set_index("fall")
        for _, fall in result.falls.iterrows():
            number = int(fall["fall"])
            density = fall["density [kg/m^3]"]
            rows.append({
                "case": name, "fall": number,
                "1 touch [s]": fall["touch_time [s]"],
                "2 max sinkage [s]": fall["sinkage_max_time [s]"],
                "3 lift-off [s]": fall["liftoff_time [s]"],
                "4 apex [s]": fall["flight_apex_time [s]"],
                "max sinkage [mm]": 1e3 * fall["sinkage_max [m]"],
                "max force [N]": fall["force_max [N]"],
                "exact work [J]": fall["work_soil [J]"],
                "triangle work [J]": fall["work_triangle [J]"],
                "at rest [ms]": 1e3 * rest["rest [s]"].get(number, 0.0),
                "stops": int(rest["stops"].get(number, 0)),
                "2 to 3 [ms]": 1e3 * (fall["liftoff_time [s]"] - fall["sinkage_max_time [s]"]),
                "rise 3 to 4 [mm]": 1e3 * fall["flight_apex [m]"],
                "density [kg/m^3]": density,
                "density law": ("-" if np.isnan(density) else "in range" if low <= density
                                <= high else "extrapolated"),
            })
    return pd.DataFrame(rows)


def extrapolated_falls(result) -> list[int]:
    """The falls whose moduli the density law extrapolates (density outside its range)."""
    if result.scenario.options.soil_change != "density-law":
        return []
    low, high = DENSITY_LAW_RANGE
    density = result.falls["density [kg/m^3]"]
    return [int(f) for f in result.falls["fall"][(density < low) | (density > high)]]


def density_warnings(result, case: str) -> list[str]:
    """The falls of `result` whose density lies outside the density law's range."""
    falls = result.falls.set_index("fall")
    outside = extrapolated_falls(result)
    if not outside:
        return []
    low, high = DENSITY_LAW_RANGE
    listed = ", ".join(f"fall {f} at {falls.loc[f, 'density [kg/m^3]']:.1f} kg/m^3"
                       for f in outside)
    return [f"{case} soil: {listed}: outside {low:g}-{high:g} kg/m^3, the range taken for the "
            "density law (Eqs. 13-14); their k_c, k_phi and k_z are extrapolations"]


def paper_notes(scenario: Scenario, by_law: dict) -> tuple[str, pd.DataFrame]:
    """Findings about the paper's equations, with numbers: Eq. 13's sign, Eq. 19's factor and
    Table 2's unit."""
    n, b = scenario.soil.n, scenario.wheel.width
    span = np.linspace(*FIGURE_6_SPAN, 501)
    k_c, k_phi = density_law_moduli(span, n, warn=False)
    density = scenario.soil.density or 1600.0
    k_c_here, k_phi_here = (float(v) for v in density_law_moduli(density, n, warn=False))
    u_c, _ = density_law_units(n)  # N/m^(n+1) per kgf/cm^(n+1), Eq. (31)
    share = k_c_here / (b * k_phi_here)
    law = {name: r.falls["sinkage_max [m]"].iloc[0] for name, r in by_law.items()}
    lunar, printed = builtin_soils()["table2-lunar"], builtin_soils()["table2-as-printed"]
    rows = [
        {"equation": "Eq. (13)", "finding": "k_c is negative over the whole range of Fig. 6",
         "numbers": f"k_c from {k_c.min() / 1e3:.0f} to {k_c.max() / 1e3:.0f} kN/m^(n+1) over "
                    f"{FIGURE_6_SPAN[0] / 1e3:g}-{FIGURE_6_SPAN[1] / 1e3:g} g/cm^3 (n = {n:g}); "
                    f"at {density / 1e3:g} g/cm^3: {k_c_here / u_c:.3f} kgf/cm^(n+1) = "
                    f"{k_c_here / 1e3:.1f} kN/m^(n+1)",
         "effect": f"k_z is proportional to k_c + b k_phi (Eq. 23 with Eq. 30, m = 0): at b = "
                   f"{b:g} m, k_c is {share:+.1%} of b k_phi, so it lowers k_z by "
                   f"{-share:.1%} from what k_phi alone would give"},
        {"equation": "Eq. (19)", "finding": "f = 1.4286 is 1.0 % above sqrt(2), the exact "
                                            "small-angle limit of Eq. (17)",
         "numbers": f"f / sqrt(2) - 1 = {TRIANGLE_FACTOR / np.sqrt(2) - 1:+.2%}; 2/f = "
                    f"{2 / TRIANGLE_FACTOR:.4f} against 0.98 sqrt(2) = {0.98 * np.sqrt(2):.4f}",
         "effect": "fall 1's max sinkage on the paper case: "
                   + ", ".join(f"{k} {v * 1e3:.2f} mm" for k, v in law.items())},
        {"equation": "Table 2", "finding": "k_c's printed unit is off by 1000",
         "numbers": f"printed k_c = {printed.k_c / 1e3:g} kN/m^(n+1) with k_phi = "
                    f"{printed.k_phi / 1e3:g} kN/m^(n+2), n = {printed.n:g}: Bekker's lunar "
                    f"soil, whose k_c is {lunar.k_c / 1e3:g} kN/m^2",
         "effect": f"at b = {b:g} m, k_c/b is {printed.k_c / b / printed.k_phi:.1f} times "
                   f"k_phi as printed and {lunar.k_c / b / lunar.k_phi:.1%} of it as Bekker's "
                   "value; both ship ('table2-as-printed', 'table2-lunar')"},
    ]
    text = ("What checking the paper's equations against each other and against their sources "
            "found. None of these changes the paper's method; each changes numbers.")
    return text, pd.DataFrame(rows)




def _setup_text(scenario) -> str:
    rover, wheel, options = scenario.rover, scenario.wheel, scenario.options
    return (
        f"Scenario '{scenario.name}': sprung mass {rover.sprung_mass:g} kg, wheel "
        f"{rover.unsprung_mass:g} kg, suspension {rover.suspension_stiffness:g} N/m and "
        f"{rover.suspension_damping:g} N s/m, wheel radius {wheel.radius:g} m and width "
        f"{wheel.width:g} m, drop {scenario.drop_height:g} m, gravity {scenario.gravity:g} m/s^2;"
        f" force law '{options.force_law}', memory '{options.memory}', soil change "
        f"'{options.soil_change}'. The paper gives none of these; the scenario file documents "
        "each choice, and docs/model.md the model and its options.\n\n"
        "The paper's points of each fall: 1 touch, 2 maximum sinkage, 3 lift-off (start of "
        "pull-out), 4 the wheel's flight apex. Its three stages: sinkage (1 to 2), dwell (2 to "
        "3: the wheel at rest, the sprung mass moving on) and pull-out (3 to 4). A wheel can stop "
        "briefly before point 2 and sink again; 'at rest' sums every stop of a fall. As the "
        "paper draws it, the soil's force is zero in dwell; the reaction that holds the wheel "
        "there is drawn apart. Unit conversions use standard gravity "
        f"{STANDARD_GRAVITY} m/s^2 (Eq. 31). Simulated by the fast engine at rtol "
        f"{scenario.run.rtol:g}; the validation chapter holds it to the scipy reference engine.")


def _claims_section(study) -> tuple[Section, pd.DataFrame]:
    grid = study.grid
    rows = []
    for number, claim in enumerate(study.claims, 1):
        counts = "; ".join(f"{law}: {int(group[claim.key].sum())} of {len(group)}"
                           for law, group in grid.groupby("soil change", sort=False))
        rows.append({"#": number, "claim": claim.claim, "basis": claim.basis,
                     "test (threshold)": claim.threshold, "measured here": claim.measured,
                     "verdict": claim.verdict, "cells where it holds": counts})
    frame = pd.DataFrame(rows)
    cells = len(grid)
    text = (
        f"Each claim of the paper's Sections 5-6, the test that decides it (its threshold), the "
        "numbers measured on this scenario and the verdict, then the number of cells of the "
        f"sensitivity grid ({cells} cells: drop height x gravity x soil-change law) where the "
        "same test holds. 'By construction' marks a claim that follows from the model's "
        "equations whatever the inputs; it is still measured, so that a broken engine would "
        f"show. The softer and harder soils are the constant case with both Bekker moduli "
        f"times {SOFTER:g} and {HARDER:g}.")
    return Section("Claims of the paper, checked", text,
                   tables=[Table("Claims", frame)]), frame


def _figures_section(study) -> Section:
    runs = study.runs
    changing = density_warnings(runs.changing, "changing")
    note = "k_0 and k_uA illustrative (the paper gives none)"
    overlap = "smaller areas are drawn over larger ones, each in its line's colour"
    captions = [
        ("fig01_pressure_sinkage", "Fig. 1: pressure-sinkage curves of the five Table 1 soils, "
                                   "Eq. (2)", []),
        ("fig02_repetitive_loading", "Fig. 2: the soil's response to repetitive loading and "
                                     f"unloading, Eqs. (7-8), Table 1 clay; {note}", []),
        ("fig03_unloading_stiffness", f"Fig. 3: Wong's unloading stiffness k_A against z_A, "
                                      f"Eq. (8); {note}", []),
        ("fig04_loading_cycle", "Fig. 4: loading O-A, unloading A-B, reloading B-A and loading "
                                "on A-C, with z_A, z_r, the elastic rebound e_1 and plastic part "
                                f"p_1 marked, Table 1 clay (n = 0.5); {note}", []),
        ("fig05_soil_over_passes", "Fig. 5: density and cohesion over passes, Eqs. (9-10), at "
                                   "several slips (slip 0: Eqs. 11-12, Table 3)", []),
        ("fig06_density_law", "Fig. 6: the density law, Eqs. (13-14), for k_c and k_phi, with "
                              "the range taken as fitted (k_c is negative throughout: see the "
                              "notes on the paper)", []),
        ("fig07_wheel_free_body", "Fig. 7: a) free body of the rigid wheel on soft soil; b) the "
                                  "equivalent triangular normal stress", []),
        ("fig08_k_z", "Fig. 8: k_z at each fall, constant vs changing soil", changing),
        ("fig09_quarter_rover", "Fig. 9: the quarter-rover model, Eqs. (25-26)", []),
        ("fig10_displacements", "Fig. 10: displacements, constant soil, with points 1-4", []),
        ("fig11_displacements", "Fig. 11: displacements, changing soil, with points 1-4",
         changing),
        ("fig12_force_time", "Fig. 12: the soil's normal force against time, constant soil", []),
        ("fig13_force_time", "Fig. 13: the soil's normal force against time, changing soil",
         changing),
        ("fig14_force_sinkage", "Fig. 14: soil force against sinkage, constant soil; a fall's "
                                f"work is the whole area under its curve ({overlap})", []),
        ("fig15_force_sinkage", "Fig. 15: soil force against sinkage, changing soil; a fall's "
                                f"work is the whole area under its curve ({overlap})", changing),
    ]
    return Section("The paper's figures",
                   "All fifteen figures, in the paper's numbering. Figs. 2, 4 and 5 are "
                   "regenerated from the models the paper takes them from; Figs. 7 and 9 are "
                   "redrawn drawings.",
                   figures=[Image(*c) for c in captions])


def _validation_section(study, checks) -> Section:
    agreement = checks["agreement"]
    matching = agreement[agreement["quantity"].str.startswith("first-impact")]
    worst = float(np.max(np.abs(matching["relative difference [%]"]))) / 100
    a1 = agreement[agreement["run"] == "A1"]
    a1_worst = float(np.max(np.abs(a1["relative difference [%]"]))) / 100
    scm = checks["scm"]
    first = scm.set_index(["run", "model"])["first-impact max sinkage [mm]"]
    triangular = f"softfall triangular / {MATCHING[1]}"
    deeper = " and ".join(f"{first[(run, triangular)] / first[(run, 'Chrono SCM')] - 1:.0%} ({run})"
                          for run in SCM_RUNS)
    text = (
        "Four checks that do not rest on the engine being right. (1) The same scenario through "
        "both engines: the compiled one and the scipy reference. (2) Closed forms: Eq. (32)'s "
        "ratio of exact to triangle work, 2/(n + 3/2) for the power law, and the linear soil "
        "(n = 1/2), where the sinkage stage is a linear ODE solved by the matrix exponential. "
        "(3) The energy audit: kinetic + spring + gravity + soil work + damper work stays equal "
        "to the energy at first contact. (4) An independent simulator: two drop tests of a rigid "
        "wheel (r = 0.25 m, b = 0.20 m) on dry sand (n = 1.1, k_c = 990 N/m^2.1, k_phi = "
        "1.5284e6 N/m^3.1) in Project Chrono's SCM deformable terrain (Chrono 10.0.0): A1 a "
        "quarter rover (40 kg on 2e4 N/m and 200 N s/m above a 10 kg wheel), B1 the 50 kg wheel "
        "alone, both at 2.43 m/s (a 0.30 m drop on Earth), for 2 s. SCM loads each grid node "
        "plastically by Bekker's law and unloads elastically with a constant stiffness K = "
        "4e7 Pa/m, so its model is softfall's 'bekker-arc' law with the 'wong' memory at "
        f"k_0 = K, k_uA = 0. softfall models B1 as two 25 kg halves joined by a stiff "
        f"({STIFF_LINK:g} N/m), critically damped link. SCM's series is sampled every 1 ms.\n\n"
        f"Where the models match ({MATCHING[0]} / {MATCHING[1]}), the first-impact maximum "
        f"sinkage agrees with SCM's to {worst:.2%} in both runs, and every compared quantity of "
        f"A1 to {a1_worst:.2%}. B1's later bounces agree less (rest depth and next landing: see "
        "the table): the stiff link is not a rigid body, and the contact episodes differ in "
        "number in both runs (SCM's grid nodes lose contact at different times, softfall's "
        "wheel is one contact). The other laws and memories show what the choice of model does: "
        f"the paper's triangular law (with the same memory) sinks {deeper} deeper at the first "
        "impact, and 'reset' digs afresh at every fall.")
    return Section("Validation", text, tables=[
        Table("Engines: fast against reference, paper case", checks["engines"],
              "values: the number of falls, then fall 1's; largest relative difference over "
              "all falls (touch times from fall 2, fall 1's being 0)"),
        Table("Closed forms", checks["closed"]),
        Table("Energy audit", checks["energy"],
              "largest |E(t) - E(0)| over the run, relative to the largest energy term"),
        Table("Chrono SCM against softfall, every force law and memory", scm,
              "sinkage: the depth of the wheel's lowest point below the original surface; "
              "times on SCM's clock (the wheel starts 1 mm above the soil)"),
        Table(f"Agreement where the models match ({MATCHING[0]} / {MATCHING[1]})", agreement),
    ], figures=[Image("validation_scm_depth", "The wheel's depth against time, Chrono SCM and "
                      "softfall: " + "; ".join(f"{k} {v[2]}" for k, v in SCM_RUNS.items()))],
        warnings=study.log.starting("validation"))


def _beyond_sections(study) -> list[Section]:
    log = study.log
    rows = []
    for kind, results in (("law", study.by_law), ("memory", study.by_memory)):
        for name, result in results.items():
            if kind == "memory" and name == study.scenario.options.memory:
                continue  # the same run as the scenario's own law
            label = (f"{name} / {study.scenario.options.memory}" if kind == "law"
                     else f"{study.scenario.options.force_law} / {name}")
            for _, fall in result.falls.iterrows():
                rows.append({"law / memory": label, "fall": int(fall["fall"]),
                             "max sinkage [mm]": 1e3 * fall["sinkage_max [m]"],
                             "max force [N]": fall["force_max [N]"],
                             "rut depth [mm]": 1e3 * fall["rut_depth [m]"]})
    grid = study.grid
    holds = "; ".join(f"{int(group['negligible'].sum())} of {len(group)} cells with soil change "
                      f"'{law}'" for law, group in grid.groupby("soil change", sort=False))
    shown = grid.copy()
    shown["sinkage difference [%]"] = 100 * shown.pop("sinkage difference [-]")
    return [
        Section("Beyond the paper: force laws and soil memories",
                "Same scenario and changing soil. 'reset' digs a deeper rut at every fall; the "
                "history-aware memories ('plastic', 'wong') do not.",
                figures=[Image("beyond_force_laws", "Force laws: per-fall max sinkage, max "
                                                    "force, rut depth"),
                         Image("beyond_memories", "Soil memories: per-fall max sinkage, max "
                                                  "force, rut depth")],
                tables=[Table("Per fall, by force law and memory", pd.DataFrame(rows))],
                warnings=log.starting(("law", "memory"))),
        Section("Beyond the paper: sensitivity of the claims",
                f"Every claim's test in each cell of drop height x gravity and each soil-change "
                f"law (yes = holds). The main conclusion (every difference between constant and "
                f"changing soil below {NEGLIGIBLE:.0%}) holds in {holds}.",
                figures=[Image("beyond_sensitivity", "Largest relative difference of max "
                                                     "sinkage between the cases")],
                tables=[Table("Sensitivity grid", shown,
                              "columns after 'sinkage difference' name the claims' tests in "
                              "the order of the claims table: " + ", ".join(
                                  c.__name__ for c in CHECKS))],
                warnings=log.starting("sensitivity")),
    ]


def _sobol_section(study) -> Section:
    """Which inputs drive each output of the paper's changing-soil case: Sobol' indices."""
    result = study.sobol
    indices = result.indices
    wide = result.indices[result.indices["index"].isin(["S1", "ST"])]["confidence"].max()
    ranges = ", ".join(f"{m.name} {m.low:g}-{m.high:g}" for m in result.study.marginals)
    total = indices[indices["index"] == "ST"]
    lines = []
    for output, rows in total.groupby("output", sort=False):
        top = rows.sort_values("value", ascending=False).iloc[0]
        lines.append(f"{output}: {top['input']} (ST {top['value']:.2f} +- "
                     f"{top['confidence']:.2f})")
    compaction = total[total["input"].isin(["multipass_k2", "multipass_k3"])]
    table = indices.pivot_table(index=["output", "input"], columns="index",
                                values=["value", "confidence"], sort=False)
    table.columns = [f"{index} {'' if kind == 'value' else '+-'}".strip()
                     for kind, index in table.columns]
    table = table.reset_index()[["output", "input", "S1", "S1 +-", "ST", "ST +-"]]
    return Section(
        "Beyond the paper: which parameters matter",
        f"The paper's question in general form: Sobol' indices (SALib, Saltelli sampling, N = "
        f"{result.study.samples}, {len(result.cases)} cases of the changing soil) of each "
        f"output over uniform inputs ({ranges}, SI). S1 is the share of an output's variance "
        "an input explains alone, ST with its interactions. The input with the largest total "
        "index, per output: " + "; ".join(lines) + ". The compaction coefficients k2, k3 "
        f"reach a total index of at most {compaction['value'].max():.2f}. Intervals are 95 % "
        f"bootstrap, up to +-{wide:.2f} at this small N; `softfall sensitivity` runs larger "
        "studies (see examples/sensitivity.toml).",
        figures=[Image("beyond_sobol_indices", "Total Sobol' index of each input, per output, "
                                               "with its 95 % interval")],
        tables=[Table("Sobol' indices of the paper case", table)], warnings=result.notes)


def sections_of(study, checks) -> tuple[list[Section], dict]:
    """The report's sections, and the tables to write as CSV (file stem -> DataFrame)."""
    scenario, runs = study.scenario, study.runs
    tables = regenerate_tables(scenario)
    claims_section, claims_frame = _claims_section(study)
    notes_text, notes = paper_notes(scenario, study.by_law)
    per_fall = per_fall_table({"constant": runs.constant, "changing": runs.changing})
    n = scenario.soil.n
    sections = [
        Section("Setup", _setup_text(scenario),
                warnings=study.log.of("constant", "changing", "changing, n = 1/2",
                                      f"moduli x {SOFTER:g}", f"moduli x {HARDER:g}")),
        claims_section,
        Section("Notes on the paper", notes_text, tables=[Table("Notes", notes)]),
        Section("Tables 1-3, regenerated from the code's data and equations",
                "Table 2's k_c unit: see the notes on the paper; both readings ship as sets.",
                tables=[Table(name, frame) for name, frame in tables.items()]),
        Section("Constant vs changing soil, fall by fall",
                "Points 1-4 as the paper defines them (2 = maximum sinkage); 'at rest' is the "
                "time the wheel spends with zero velocity in the fall (the sum of its stops, "
                "counted in 'stops'), '2 to 3' the time from maximum sinkage to lift-off. The "
                f"triangle of Eq. (32) overestimates the exact work by (n + 3/2)/2 - 1 = "
                f"{(n + 1.5) / 2 - 1:.1%} at n = {n:g}, at every fall (the power law's ratio).",
                tables=[Table("Per-fall comparison", per_fall)],
                warnings=density_warnings(runs.changing, "changing")),
        _figures_section(study),
        _validation_section(study, checks),
        *_beyond_sections(study),
        _sobol_section(study),
    ]
    csv = {"claims": claims_frame, "notes_on_the_paper": notes, "per_fall": per_fall,
           "sensitivity": study.grid, "sobol_indices": study.sobol.indices,
           **{k.replace(" ", "_").lower(): v for k, v in tables.items()},
           **{f"validation_{k}": v for k, v in checks.items() if k != "traces"}}
    return sections, csv
