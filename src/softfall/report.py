"""``softfall paper``: the paper's figures, tables and claims, reproduced and checked.

Runs the paper's study (``examples/paper.toml``) with the soil constant and changing, draws the
paper's figures (same numbering), regenerates Tables 1-3 from the code's data and equations,
states each claim of the paper's Results and Discussion with the numbers measured here and a
verdict, and goes beyond the paper (force laws, soil memories, sensitivity to drop height and
gravity). Writes one self-contained HTML file, a Markdown version, and the data behind every
figure and table as CSV.
"""

import base64
import html
import io
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np
import pandas as pd

from . import plots
from .errors import SoftfallInputError
from .outputs import write_atomically
from .scenario import Scenario, load_scenario
from .simulate import simulate
from .soil_change import STANDARD_GRAVITY, multipass_factor
from .soils import builtin_soils
from .units import split_key

#: A difference between the constant and changing cases below this is called negligible.
NEGLIGIBLE = 0.05

#: Two shares of change closer than this (absolute) count as the same pattern.
SAME_PATTERN = 0.05

#: Soil-change laws compared in the sensitivity grid.
SOIL_CHANGES = ("density-law", "reece")

#: Drop heights [m] and gravities [m/s^2] of the sensitivity grid.
GRID_HEIGHTS = (0.05, 0.15, 0.3)
GRID_GRAVITIES = (1.62, 3.71, 9.81)

#: Plate width [m] for the plate figures (Figs. 1, 4); the paper does not give one.
PLATE_WIDTH = 0.1


@dataclass
class Claim:
    """One claim of the paper, what was measured, and the verdict."""

    claim: str
    measured: str
    verdict: str
    numbers: dict = field(default_factory=dict)


def with_options(scenario: Scenario, **options) -> Scenario:
    return replace(scenario, options=replace(scenario.options, **options))


def simulate_quietly(scenario):
    with warnings.catch_warnings(record=True):
        warnings.simplefilter("always")
        return simulate(scenario)


def _falls(result, column):
    return result.falls[column].to_numpy()


def _relative_difference(a, b):
    count = min(len(a), len(b))
    return np.abs(a[:count] - b[:count]) / np.abs(b[:count])


def case_difference(constant, changing, column="sinkage_max [m]") -> float:
    """Largest relative difference of a per-fall quantity between the two cases."""
    return float(np.nanmax(_relative_difference(_falls(changing, column),
                                                 _falls(constant, column))))


def _share_of_first_step(result, column="sinkage_max [m]"):
    values = _falls(result, column)
    if len(values) < 3:
        return float("nan")
    steps = np.abs(np.diff(values))
    return float(steps[0] / steps.sum())


def _first_drop(result, column="sinkage_max [m]"):
    values = _falls(result, column)
    return float(1 - values[1] / values[0]) if len(values) > 1 else float("nan")


def check_claims(scenario: Scenario, constant, changing, linear_soil) -> list[Claim]:
    """Each claim of the paper's Results and Discussion, measured on the two cases.

    `linear_soil` is the changing case re-run with ``n = 1/2``.
    """
    claims = []
    k_const, k_change = _falls(constant, "k_z [N/m^(n+1/2)]"), _falls(changing,
                                                                      "k_z [N/m^(n+1/2)]")
    spread = float(np.max(np.abs(k_const / k_const[0] - 1)))
    claims.append(Claim(
        "k_z stays constant over the falls when the soil's parameters are kept constant (Fig. 8)",
        f"k_z = {k_const[0] / 1e3:.4g} kN/m^(n+1/2) at every one of {len(k_const)} falls; "
        f"largest relative deviation {spread:.1e}",
        "holds" if spread < 1e-12 else "does not hold", {"k_z": k_const[0], "spread": spread}))
    rising = bool(np.all(np.diff(k_change) > 0))
    ratios = k_change / k_change[0]
    claims.append(Claim(
        "k_z increases rapidly with each additional fall when the soil's parameters change "
        "(Fig. 8)",
        "k_z relative to fall 1: " + ", ".join(f"{r:.3f}" for r in ratios),
        "holds" if rising else "does not hold", {"last_over_first": ratios[-1]}))

    sinkage = _falls(changing, "sinkage_max [m]")
    steps = np.abs(np.diff(sinkage))
    largest = int(np.argmax(steps)) + 1 if len(steps) else 0
    claims.append(Claim(
        "With changing soil the major change occurs between the first and second fall, and the "
        "changes between the second and later falls are small",
        "change of max sinkage between consecutive falls [mm]: "
        + ", ".join(f"{s * 1e3:.3g}" for s in steps)
        + f"; the largest is between falls {largest} and {largest + 1}",
        "holds" if largest == 1 else "does not hold", {"first_step": steps[0] if len(steps)
                                                        else float("nan")}))
    share_constant = _share_of_first_step(constant)
    share_changing = _share_of_first_step(changing)
    clearly = share_constant < share_changing - SAME_PATTERN
    claims.append(Claim(
        "With constant soil the change is gradual along the whole period, while with changing "
        "soil it is concentrated between the first and second fall",
        f"share of the whole change of max sinkage that happens between falls 1 and 2: "
        f"{share_constant:.1%} (constant) vs {share_changing:.1%} (changing); the drop from "
        f"fall 1 to 2 is {_first_drop(constant):.1%} (constant) and {_first_drop(changing):.1%} "
        "(changing) of fall 1's sinkage",
        "holds" if clearly else f"does not hold: the shares differ by less than "
        f"{SAME_PATTERN:.0%}, both cases change in much the same pattern",
        {"share_constant": share_constant, "share_changing": share_changing}))

    work_constant, work_changing = _falls(constant, "work_soil [J]"), _falls(changing,
                                                                             "work_soil [J]")
    first = abs(work_changing[0] / work_constant[0] - 1)
    claims.append(Claim(
        "The energy dissipated in the first fall is the same in both cases",
        f"work of the soil force in fall 1: {work_constant[0]:.6g} J (constant), "
        f"{work_changing[0]:.6g} J (changing); relative difference {first:.1e}",
        "holds" if first < 1e-9 else "does not hold", {"work_1": work_changing[0],
                                                      "difference": first}))
    later_steps = {name: np.abs(np.diff(work[1:])) / work[0]
                   for name, work in (("constant", work_constant), ("changing", work_changing))}
    mean_steps = {name: float(np.mean(steps)) if len(steps) else float("nan")
                  for name, steps in later_steps.items()}
    claims.append(Claim(
        "The energy dissipated changes gradually from fall to fall with constant soil, and "
        "little between the successive falls after the second with changing soil",
        "mean change of soil work between successive falls after the second, relative to fall "
        f"1: {mean_steps['constant']:.1%} (constant), {mean_steps['changing']:.1%} (changing)",
        "holds" if mean_steps["changing"] < mean_steps["constant"] else "does not hold: the "
        "changing case's later falls differ no less than the constant case's", mean_steps))

    n = scenario.soil.n
    error = _falls(changing, "work_triangle [J]") / _falls(changing, "work_soil [J]") - 1
    linear_error = np.abs(_falls(linear_soil, "work_triangle [J]")
                          / _falls(linear_soil, "work_soil [J]") - 1)
    claims.append(Claim(
        "The work of the normal force is approximated by the triangle F_max z_m / 2 (Eq. 32)",
        f"triangle over exact work - 1, per fall, at n = {n:g}: "
        + ", ".join(f"{e:+.1%}" for e in error)
        + f" (theory: (n + 3/2)/2 - 1 = {(n + 1.5) / 2 - 1:+.1%})",
        "depends on n: exact only at n = 1/2, an overestimate for n > 1/2"
        if abs((n + 1.5) / 2 - 1) > 1e-9 else "holds", {"error": float(error[0])}))
    claims.append(Claim(
        "For n = 1/2 the approximated work is that of a linear spring (exact)",
        f"same scenario with n = 1/2: largest |triangle/exact - 1| = "
        f"{np.nanmax(linear_error):.1e} over {len(linear_error)} falls",
        "holds" if np.nanmax(linear_error) < 1e-6 else "does not hold",
        {"error": float(np.nanmax(linear_error)),
         "sinkage_1": float(_falls(linear_soil, "sinkage_max [m]")[0])}))

    difference = {column: case_difference(constant, changing, column) for column in
                  ("sinkage_max [m]", "force_max [N]", "work_soil [J]")}
    worst = max(difference.values())
    claims.append(Claim(
        "Keeping the soil's parameters unchanged has a negligible effect on the rover's dynamic "
        "response (the paper's main conclusion)",
        "largest relative difference between the cases over the common falls: "
        + ", ".join(f"{split_key(c)[0]} {v:.1%}" for c, v in difference.items())
        + f" (negligible taken as below {NEGLIGIBLE:.0%})",
        "holds" if worst < NEGLIGIBLE else "does not hold for this scenario with soil change "
        f"'{scenario.options.soil_change}'; it depends on the soil-change law, see the "
        "sensitivity grid", difference))

    soil = scenario.soil
    slip_share = float(multipass_factor(1, 1.0, soil.multipass_k1, soil.multipass_k2,
                                        soil.multipass_k3) - multipass_factor(
        1, 0.0, soil.multipass_k1, soil.multipass_k2, soil.multipass_k3))
    claims.append(Claim(
        "The slip terms of Eqs. (9-10) add up to 16.7 % to the soil's density and cohesion",
        f"(1 - exp(-i_p/k_1)) k_2 at full slip i_p = 1 with k_1 = {soil.multipass_k1:g}, "
        f"k_2 = {soil.multipass_k2:g}: {slip_share:.2%}",
        "holds" if round(100 * slip_share, 1) == 16.7 else "does not hold",
        {"slip_share": slip_share}))
    return claims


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


COMPARED = {
    "sinkage_max [m]": ("max sinkage [mm]", 1e3),
    "force_max [N]": ("max force [N]", 1.0),
    "work_soil [J]": ("exact work [J]", 1.0),
    "work_triangle [J]": ("triangle work [J]", 1.0),
    "dwell_time [s]": ("dwell [ms]", 1e3),
    "flight_apex [m]": ("flight apex [mm]", 1e3),
}


def case_comparison(constant, changing) -> pd.DataFrame:
    """Per-fall comparison of the two cases, with the triangle's error."""
    rows = []
    for name, result in (("constant", constant), ("changing", changing)):
        for _, fall in result.falls.iterrows():
            row = {"case": name, "fall": int(fall["fall"])}
            for column, (label, factor) in COMPARED.items():
                row[label] = fall[column] * factor
            row["triangle error [%]"] = 100 * (fall["work_triangle [J]"] / fall["work_soil [J]"]
                                               - 1)
            rows.append(row)
    return pd.DataFrame(rows)


def sensitivity_grid(scenario: Scenario, heights, gravities, advance) -> pd.DataFrame:
    """The main conclusion's metric over drop height and gravity, for both soil-change laws."""
    rows = []
    for gravity in gravities:
        for height in heights:
            base = replace(scenario, drop_height=height, gravity=gravity)
            constant = simulate_quietly(with_options(base, soil_change="none"))
            for law in SOIL_CHANGES:
                if law == "density-law" and base.soil.moduli != "density-law":
                    continue
                changing = simulate_quietly(with_options(base, soil_change=law))
                rows.append({"soil change": law, "gravity [m/s^2]": gravity,
                             "drop_height [m]": height, "falls": len(changing.falls),
                             "sinkage difference [-]": case_difference(constant, changing)})
            advance()
    return pd.DataFrame(rows)


# --- writing ---------------------------------------------------------------------------------


@dataclass
class Section:
    title: str
    text: str = ""
    figures: list = field(default_factory=list)  # (file stem, caption)
    tables: list = field(default_factory=list)  # (title, DataFrame)


def _png_bytes(figure) -> bytes:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=120)
    return buffer.getvalue()


def _svg_bytes(figure) -> bytes:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="svg")
    return buffer.getvalue()


def _bytes_writer(content: bytes):
    return lambda path: Path(path).write_bytes(content)


def _html(sections, images, title) -> str:
    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>"
             f"{html.escape(title)}</title><style>body{{font-family:sans-serif;max-width:1100px;"
             "margin:2em auto;padding:0 1em;color:#222}table{border-collapse:collapse;"
             "font-size:0.85em;margin:1em 0}td,th{border:1px solid #bbb;padding:3px 6px;"
             "text-align:left}th{background:#eee}img{max-width:100%}figure{margin:1.5em 0}"
             ".holds{color:#176117}.not{color:#a31515}.depends{color:#8a5a00}</style></head>"
             f"<body><h1>{html.escape(title)}</h1>"]
    for section in sections:
        parts.append(f"<h2>{html.escape(section.title)}</h2>")
        if section.text:
            parts.append("".join(f"<p>{html.escape(p)}</p>" for p in section.text.split("\n\n")))
        for caption, table in section.tables:
            parts.append(f"<h3>{html.escape(caption)}</h3>")
            parts.append(table.to_html(index=False, float_format=lambda v: f"{v:.5g}",
                                       na_rep="-", escape=True, classes="data"))
        for stem, caption in section.figures:
            encoded = base64.b64encode(images[stem]).decode("ascii")
            parts.append(f"<figure><img alt='{html.escape(caption)}' "
                         f"src='data:image/png;base64,{encoded}'><figcaption>"
                         f"{html.escape(caption)}</figcaption></figure>")
    parts.append("</body></html>")
    return "".join(parts)


def _markdown(sections, title) -> str:
    lines = [f"# {title}", ""]
    for section in sections:
        lines += [f"## {section.title}", ""]
        if section.text:
            lines += [section.text, ""]
        for caption, table in section.tables:
            lines += [f"### {caption}", "", table.to_markdown(index=False, floatfmt=".5g"), ""]
        for stem, caption in section.figures:
            lines += [f"![{caption}](figures/{stem}.png)", "", f"*{caption}*", ""]
    return "\n".join(lines)


def refuse_clobber(out_dir: Path, force: bool) -> tuple[Path, Path]:
    """The report's HTML and Markdown paths; raises if either exists and `force` is false."""
    paths = (Path(out_dir) / "report.html", Path(out_dir) / "report.md")
    for path in paths:
        if path.exists() and not force:
            raise SoftfallInputError(
                f"output {str(path)!r} exists; refusing to overwrite (use --force)")
    return paths


def build_report(scenario_path, out_dir, *, force=False, heights=GRID_HEIGHTS,
                 gravities=GRID_GRAVITIES, progress=None, before_run=None) -> Path:
    """Run the study of `scenario_path` and write the report into `out_dir`; returns the HTML.

    `progress`, if given, is called as ``progress(description, fraction_done)``; `before_run`
    once the inputs are checked.
    """
    out_dir = Path(out_dir)
    html_path, markdown_path = refuse_clobber(out_dir, force)
    scenario = load_scenario(scenario_path)
    if scenario.options.soil_change == "none":
        raise SoftfallInputError(
            f"model.soil_change = 'none' in {str(scenario_path)!r}: the paper's study compares "
            "constant with changing soil; give 'density-law' or 'reece'")
    if before_run:
        before_run()
    total = 4 + 3 + 3 + len(heights) * len(gravities) + 1
    done = [0]

    def advance(what=""):
        done[0] += 1
        if progress:
            progress(what, done[0] / total)

    changing = simulate_quietly(scenario)
    constant = simulate_quietly(with_options(scenario, soil_change="none"))
    linear = simulate_quietly(replace(scenario, soil=replace(scenario.soil, n=0.5)))
    advance("paper cases")
    claims = check_claims(scenario, constant, changing, linear)
    tables = regenerate_tables(scenario)
    advance("claims and tables")

    figures = {}
    table_1_soils = {n: s for n, s in builtin_soils().items() if "Table 1" in s.source}
    figures["fig01_pressure_sinkage"] = plots.pressure_sinkage_curves(table_1_soils, PLATE_WIDTH)
    soil = scenario.soil
    note = "illustrative k_0, k_uA: the paper gives none"
    deepest = float(np.nanmax(_falls(changing, "sinkage_max [m]")))
    if soil.has_wong:
        figures["fig03_unloading_stiffness"] = plots.unloading_stiffness(
            soil.wong_k0, soil.wong_kuA, 2 * deepest, note)
        figures["fig04_loading_cycle"] = plots.loading_cycle(
            soil, PLATE_WIDTH,
            [0.5 * deepest, 0.0, deepest, 0.0, 1.5 * deepest], note)
    figures["fig06_density_law"] = plots.density_law(soil.n)
    figures["fig08_k_z"] = plots.k_z_per_fall({"constant": constant, "changing": changing},
                                              min(5, len(changing.falls)))
    advance("plate and soil figures")
    offset = 0.2
    for number, case, result in ((10, "constant", constant), (11, "changing", changing)):
        figures[f"fig{number}_displacements"] = plots.displacements(result, number, case, offset)
    for number, case, result in ((12, "constant", constant), (13, "changing", changing)):
        figures[f"fig{number}_force_time"] = plots.force_time(result, number, case)
    for number, case, result in ((14, "constant", constant), (15, "changing", changing)):
        figures[f"fig{number}_force_sinkage"] = plots.force_sinkage(result, number, case)
    advance("time-series figures")

    shown = {"sinkage_max [m]": ("max sinkage [mm]", 1e3), "force_max [N]": ("max force [N]", 1),
             "rut_depth [m]": ("rut depth [mm]", 1e3)}
    by_law = {}
    for law in ("triangular", "triangular-exact", "bekker-arc"):
        by_law[law] = simulate_quietly(with_options(scenario, force_law=law))
        advance(f"law {law}")
    by_memory = {}
    for memory in ("reset", "plastic", "wong"):
        if memory == "wong" and not soil.has_wong:
            advance(f"memory {memory}: soil has no Wong moduli")
            continue
        by_memory[memory] = simulate_quietly(with_options(scenario, memory=memory))
        advance(f"memory {memory}")
    figures["beyond_force_laws"] = plots.per_fall_comparison(
        by_law, shown, "Force laws on the paper's scenario (memory 'reset', changing soil)")
    figures["beyond_memories"] = plots.per_fall_comparison(
        by_memory, shown, "Soil memories on the paper's scenario (law 'triangular', changing soil)")
    grid = sensitivity_grid(scenario, heights, gravities, lambda: advance("sensitivity grid"))
    figures["beyond_sensitivity"] = plots.sensitivity_heatmap(
        grid, "sinkage difference [-]",
        "Largest difference of max sinkage, changing vs constant soil")

    images = {stem: _png_bytes(figure) for stem, (figure, _) in figures.items()}
    claims_table = pd.DataFrame([{"claim": c.claim, "measured here": c.measured,
                                  "verdict": c.verdict} for c in claims])
    holds = {law: (int((group["sinkage difference [-]"] < NEGLIGIBLE).sum()), len(group))
             for law, group in grid.groupby("soil change")}
    sections = _sections(scenario, tables, case_comparison(constant, changing), claims_table,
                         grid, holds, by_law, by_memory, figures)
    title = "softfall: the paper's figures, tables and claims, reproduced"

    files = {html_path: _html(sections, images, title).encode(),
             markdown_path: _markdown(sections, title).encode(),
             out_dir / "claims.csv": claims_table.to_csv(index=False).encode()}
    for stem, (figure, data) in figures.items():
        files[out_dir / "figures" / f"{stem}.png"] = images[stem]
        files[out_dir / "figures" / f"{stem}.svg"] = _svg_bytes(figure)
        files[out_dir / "figures" / f"{stem}.csv"] = data.to_csv(index=False).encode()
    for name, table in {**tables, "per-fall comparison": case_comparison(constant, changing),
                        "sensitivity": grid}.items():
        files[out_dir / "tables" / f"{name.replace(' ', '_').lower()}.csv"] = table.to_csv(
            index=False).encode()
    for path, content in files.items():
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomically(path, _bytes_writer(content))
    advance("written")
    return html_path


def _sections(scenario, tables, comparison, claims_table, grid, holds, by_law, by_memory,
              figures) -> list[Section]:
    options = scenario.options
    figure_captions = {
        "fig01_pressure_sinkage": "Fig. 1: pressure-sinkage curves of the five Table 1 soils",
        "fig03_unloading_stiffness": "Fig. 3: Wong's unloading stiffness k_A against z_A "
                                     "(illustrative k_0, k_uA)",
        "fig04_loading_cycle": "Fig. 4: a loading-unloading-reloading cycle, Eqs. (7-8) "
                               "(illustrative k_0, k_uA)",
        "fig06_density_law": "Fig. 6: the density law (13-14) for k_c and k_phi, with the range "
                             "taken as fitted",
        "fig08_k_z": "Fig. 8: k_z at each fall, constant vs changing soil",
        "fig10_displacements": "Fig. 10: displacements, constant soil, with points 1-4",
        "fig11_displacements": "Fig. 11: displacements, changing soil, with points 1-4",
        "fig12_force_time": "Fig. 12: soil force against time, constant soil",
        "fig13_force_time": "Fig. 13: soil force against time, changing soil",
        "fig14_force_sinkage": "Fig. 14: soil force against sinkage, constant soil",
        "fig15_force_sinkage": "Fig. 15: soil force against sinkage, changing soil",
    }
    paper_figures = [(stem, caption) for stem, caption in figure_captions.items()
                     if stem in figures]
    setup = (
        f"Scenario '{scenario.name}': sprung mass {scenario.rover.sprung_mass:g} kg, wheel "
        f"{scenario.rover.unsprung_mass:g} kg, suspension {scenario.rover.suspension_stiffness:g}"
        f" N/m and {scenario.rover.suspension_damping:g} N s/m, wheel radius "
        f"{scenario.wheel.radius:g} m and width {scenario.wheel.width:g} m, drop "
        f"{scenario.drop_height:g} m, gravity {scenario.gravity:g} m/s^2; force law "
        f"'{options.force_law}', memory '{options.memory}', soil change '{options.soil_change}'."
        " The paper gives none of these; examples/paper.toml documents each choice.\n\n"
        "Points 1-4 of each fall: 1 touch, 2 deepest point (start of dwell), 3 lift-off (start "
        "of pull-out), 4 the wheel's flight apex. During dwell the soil force shown is the "
        f"reaction holding the wheel; the paper draws zero there. Unit conversions use standard "
        f"gravity {STANDARD_GRAVITY} m/s^2 (Eq. 31). Simulated by the fast engine at rtol "
        f"{scenario.run.rtol:g}; the tests hold the scipy reference engine to the same falls and "
        "1e-6 agreement."
    )
    return [
        Section("Setup", setup),
        Section("Claims of the paper, checked",
                "Each claim of the Results and Discussion, the numbers measured here, and a "
                "verdict.", tables=[("Claims", claims_table)]),
        Section("Tables 1-3, regenerated from the code's data and equations",
                "Table 2's k_c is printed in kN/m^(n+1); with k_phi = 820 kN/m^(n+2) and n = 1 "
                "these are Bekker's lunar-soil values, whose k_c is 1.4 kN/m^2: the printed unit "
                "is off by 1000. Both readings ship as sets.",
                tables=list(tables.items())),
        Section("Constant vs changing soil, fall by fall",
                tables=[("Per-fall comparison", comparison)]),
        Section("The paper's figures", figures=paper_figures),
        Section("Beyond the paper: force laws and soil memories",
                "Same scenario and changing soil; 'reset' digs a deeper rut at every fall, the "
                "history-aware memories ('plastic', 'wong') do not.",
                figures=[("beyond_force_laws", "Force laws: per-fall max sinkage, max force, "
                                               "rut depth"),
                         ("beyond_memories", "Soil memories: per-fall max sinkage, max force, "
                                             "rut depth")],
                tables=[(f"Per fall, {name}", result.falls[["fall", "sinkage_max [m]",
                                                            "force_max [N]", "rut_depth [m]"]])
                        for name, result in {**by_law, **by_memory}.items()]),
        Section("Beyond the paper: sensitivity of the main conclusion",
                f"The main conclusion (the difference between constant and changing soil is "
                f"negligible, taken as below {NEGLIGIBLE:.0%} in max sinkage) holds in "
                + "; ".join(f"{held} of {cells} cells of drop height x gravity with soil "
                            f"change '{law}'" for law, (held, cells) in holds.items()) + ".",
                figures=[("beyond_sensitivity", "Largest relative difference of max sinkage "
                                                "between the cases")],
                tables=[("Sensitivity grid", grid)]),
    ]
