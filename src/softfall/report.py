"""``softfall paper``: the paper's figures, tables and claims, reproduced, checked and validated.

Runs the paper's study (``examples/paper.toml``) with the soil constant and changing, draws the
paper's fifteen figures (same numbering), regenerates Tables 1-3 from the code's data and
equations, checks each claim of the paper's Results and Discussion (:mod:`softfall.claims`) on
the scenario and over a grid of drop heights and gravities, notes what was found about the
paper's equations, validates the model (:mod:`softfall.validation`) and goes beyond the paper
(force laws, soil memories). Every warning raised on the way is collected and shown. Writes one
self-contained HTML file, a Markdown version, and the data behind every figure and table as CSV.
"""

import datetime
import hashlib
import io
import multiprocessing
import signal
import sys
import tempfile
import threading
from concurrent.futures import ProcessPoolExecutor
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, replace
from functools import partial
from importlib.metadata import version
from pathlib import Path

import pandas as pd

from . import claims, plots, schematics, validation
from .claims import WarningLog, check_claims, claims_over_grid, run_cases, with_options
from .errors import SoftfallInputError
from .outputs import prepare_outputs, write_set
from .page import render_html, render_markdown
from .report_text import FIGURE_6_SPAN, density_warnings, extrapolated_falls, sections_of
from .scenario import Scenario, load_scenario
from .soils import builtin_soils
from .study_plots import total_index_map

#: Drop heights [m] and gravities [m/s^2] of the sensitivity grid.
GRID_HEIGHTS = (0.05, 0.15, 0.3)
GRID_GRAVITIES = (1.62, 3.71, 9.81)

#: Plate width [m] for the plate figures (Figs. 1, 2, 4); the paper does not give one.
PLATE_WIDTH = 0.1

#: The soil of Figs. 2-4 (a Table 1 soil whose curve bends visibly, n = 0.5) and Wong's
#: unloading moduli k_0 [N/m^3], k_uA [N/m^4] drawn with it: illustrative, the paper gives none.
WONG_FIGURE_SOIL = "clay"
ILLUSTRATIVE_WONG = (4.0e6, 1.5e8)
WONG_NOTE = "illustrative k_0 = 4 MN/m^3, k_uA = 150 MN/m^4: the paper gives none"

#: The paper case's sensitivity study (its changing soil): each input's uniform range (SI) and
#: the base samples N (N (D + 2) cases: first-order and total indices), kept small so that
#: the report stays fast. Density: the range the density law was fitted over (Eqs. 13-14);
#: Table 2's k2, k3: +-50 %.
SOBOL_INPUTS = {"density": (1500.0, 1800.0), "multipass_k2": (0.0836, 0.2508),
                "multipass_k3": (0.0174, 0.0522), "drop_height": (0.05, 0.3),
                "suspension_damping": (50.0, 400.0)}
SOBOL_SAMPLES = 256


def paper_sensitivity(scenario: Scenario):
    """Sobol' indices of the outputs of :mod:`softfall.study_outputs` over
    :data:`SOBOL_INPUTS` around `scenario` (a :class:`softfall.sensitivity.Sensitivity`)."""
    from .sensitivity import run_sensitivity
    from .study import Marginal
    from .study import Study as SensitivityStudy
    from .study_outputs import engine_evaluator

    marginals = [Marginal.uniform(name, *bounds) for name, bounds in SOBOL_INPUTS.items()]
    options = {"second_order": False, "levels": 4, "max_interval": 0.1, "resamples": 100}
    return run_sensitivity(SensitivityStudy(scenario, marginals, "sobol", SOBOL_SAMPLES, 0,
                                            options=options), engine_evaluator(scenario))


# --- the study -------------------------------------------------------------------------------


@dataclass
class Study:
    scenario: Scenario
    runs: claims.Runs
    claims: list
    grid: pd.DataFrame
    by_law: dict
    by_memory: dict
    log: WarningLog
    sobol: object = None  # softfall.sensitivity.Sensitivity of the paper case


def run_study(scenario, heights, gravities, advance) -> Study:
    log = WarningLog()
    runs = run_cases(scenario, log)
    advance("paper cases")
    by_law = {"triangular": runs.changing}
    for law in ("triangular-exact", "bekker-arc"):
        by_law[law] = log.simulate(with_options(scenario, force_law=law), f"law {law}")
    by_memory = {"reset": runs.changing}
    for memory in ("plastic", "wong"):
        if memory == "wong" and not scenario.soil.has_wong:
            continue
        by_memory[memory] = log.simulate(with_options(scenario, memory=memory),
                                         f"memory {memory}")
    advance("force laws and memories")
    grid = claims_over_grid(scenario, heights, gravities, log,
                            lambda: advance("sensitivity grid"))
    sobol = paper_sensitivity(scenario)
    advance("sensitivity indices")
    return Study(scenario, runs, check_claims(scenario, runs), grid, by_law, by_memory, log,
                 sobol)


def draw_figures(study: Study) -> dict:
    """Every figure of the report: stem -> (Figure, DataFrame)."""
    scenario, runs = study.scenario, study.runs
    soils = builtin_soils()
    table_1 = {n: s for n, s in soils.items() if "Table 1" in s.source}
    wong_soil = replace(soils[WONG_FIGURE_SOIL], wong_k0=ILLUSTRATIVE_WONG[0],
                        wong_kuA=ILLUSTRATIVE_WONG[1])
    passes = max(5, len(runs.changing.falls))
    figures = {
        "fig01_pressure_sinkage": plots.pressure_sinkage_curves(table_1, PLATE_WIDTH),
        "fig02_repetitive_loading": plots.repetitive_loading(wong_soil, PLATE_WIDTH,
                                                             (0.02, 0.04, 0.06), WONG_NOTE),
        "fig03_unloading_stiffness": plots.unloading_stiffness(*ILLUSTRATIVE_WONG, 0.08,
                                                               WONG_NOTE),
        "fig04_loading_cycle": plots.loading_cycle(wong_soil, PLATE_WIDTH, 0.04, WONG_NOTE),
        "fig05_soil_over_passes": plots.soil_over_passes(
            scenario.soil, passes, (0.0, 0.05, 0.2, 1.0), scenario.soil.density or 1600.0),
        "fig06_density_law": plots.density_law(scenario.soil.n, FIGURE_6_SPAN),
        "fig07_wheel_free_body": schematics.wheel_free_body(),
        "fig08_k_z": plots.k_z_per_fall({"constant": runs.constant, "changing": runs.changing},
                                        min(5, len(runs.changing.falls)),
                                        {"changing": extrapolated_falls(runs.changing)}),
        "fig09_quarter_rover": schematics.quarter_rover(),
    }
    offset = 0.2
    for number, case in ((10, "constant"), (11, "changing")):
        figures[f"fig{number}_displacements"] = plots.displacements(getattr(runs, case), number,
                                                                    case, offset)
        figures[f"fig{number + 2}_force_time"] = plots.force_time(getattr(runs, case),
                                                                  number + 2, case)
        figures[f"fig{number + 4}_force_sinkage"] = plots.force_sinkage(getattr(runs, case),
                                                                        number + 4, case)
    shown = {"sinkage_max [m]": ("max sinkage [mm]", 1e3), "force_max [N]": ("max force [N]", 1),
             "rut_depth [m]": ("rut depth [mm]", 1e3)}
    options = scenario.options
    figures["beyond_force_laws"] = plots.per_fall_comparison(
        study.by_law, shown, f"Force laws on the paper's scenario (memory '{options.memory}', "
                             "changing soil)")
    figures["beyond_memories"] = plots.per_fall_comparison(
        study.by_memory, shown, f"Soil memories on the paper's scenario (law "
                                f"'{options.force_law}', changing soil)")
    figures["beyond_sensitivity"] = plots.sensitivity_heatmap(
        study.grid, "sinkage difference [-]",
        "Largest difference of max sinkage, changing vs constant soil")
    figures["beyond_sobol_indices"] = (total_index_map(study.sobol.indices),
                                       study.sobol.indices)
    return dict(sorted(figures.items()))


def png_bytes(figure) -> bytes:
    buffer = io.BytesIO()
    figure.savefig(buffer, format="png", dpi=120)
    return buffer.getvalue()


def svg_bytes(figure) -> bytes:
    """The figure as SVG, in the layout its PNG (:func:`png_bytes`, drawn first) was drawn in:
    laid out again at the SVG's 72 dpi, its axes would move by under 0.2 % of the figure, for a
    quarter of the SVG's time. (The figure keeps that layout from then on.)"""
    figure.set_layout_engine("none")
    buffer = io.BytesIO()
    figure.savefig(buffer, format="svg")
    return buffer.getvalue()


def _png_and_svg(figure) -> tuple[bytes, bytes]:
    return png_bytes(figure), svg_bytes(figure)


_SHARED_FIGURES: list = []  # the figures a forked renderer inherits (:func:`rendered`)


def _render_shared(index: int, folder: str) -> int:
    """A renderer's task: figure `index` into `folder` as INDEX.png and INDEX.svg. (Its answer
    through the pool's pipe is then a few bytes, which a pipe passes whole: a renderer stopped
    at a Ctrl-C as it answered with the images themselves could leave a message half sent,
    which the pool would wait on for ever.)"""
    png, svg = _png_and_svg(_SHARED_FIGURES[index])
    (Path(folder) / f"{index}.png").write_bytes(png)
    (Path(folder) / f"{index}.svg").write_bytes(svg)
    return index


def _ignore_interrupts() -> None:
    """A renderer's start: it ignores Ctrl-C (the report stops in its parent), which its
    parent held for it across the fork."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGINT})


def rendered(figures: list) -> list[tuple[bytes, bytes]]:
    """Each figure as (PNG, SVG) bytes, in order. Rendering is most of a report's time (on
    two cores, ~11 s of ~17 s), so on Linux with more than one core and no other thread
    running (a fork copies only the calling thread, and another's locks would stay held in
    the copy) the figures are shared out over forked processes, which have them already; else,
    or if a renderer dies, they are rendered here, one by one. A renderer ignores Ctrl-C (the
    report stops here): Ctrl-C is held from before the forks until each ignores it, so that a
    terminal's Ctrl-C, which reaches them all, never finds one still taking it. On Ctrl-C the
    renderers are stopped at once (they hold nothing but figures, and write their images to
    files of a temporary folder), rather than waited for through the figures they have begun
    and queued: seconds on a busy machine."""
    from .batch import available_cores

    workers = min(available_cores(), len(figures))
    if workers < 2 or sys.platform != "linux" or threading.active_count() > 1:
        return [_png_and_svg(figure) for figure in figures]
    _SHARED_FIGURES[:] = figures
    others = multiprocessing.active_children()  # (the caller's own, left alone on Ctrl-C)
    folder = tempfile.TemporaryDirectory(prefix="softfall-figures-")
    pool = ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork"),
                               initializer=_ignore_interrupts)
    try:
        held = signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGINT})
        try:  # (the pool forks its renderers at the first task)
            done = pool.map(partial(_render_shared, folder=folder.name), range(len(figures)))
        finally:
            signal.pthread_sigmask(signal.SIG_SETMASK, held)
        images = Path(folder.name)
        return [((images / f"{index}.png").read_bytes(), (images / f"{index}.svg").read_bytes())
                for index in done]
    except BrokenProcessPool:
        return [_png_and_svg(figure) for figure in figures]
    except KeyboardInterrupt:
        for renderer in set(multiprocessing.active_children()) - set(others):
            renderer.terminate()
        raise
    finally:  # (on Ctrl-C, the figures not yet begun are dropped)
        pool.shutdown(wait=True, cancel_futures=True)
        folder.cleanup()
        _SHARED_FIGURES.clear()


def stamp(scenario_path) -> str:
    digest = hashlib.sha256(Path(scenario_path).read_bytes()).hexdigest()
    when = datetime.datetime.now(datetime.UTC).strftime("%Y-%m-%d %H:%M UTC")
    return (f"softfall {version('softfall')}, {when}; scenario {Path(scenario_path).name} "
            f"(sha256 {digest[:16]})")


def build_report(scenario_path, out_dir, *, force=False, heights=GRID_HEIGHTS,
                 gravities=GRID_GRAVITIES, progress=None, before_run=None) -> Path:
    """Run the study of `scenario_path` and write the report into `out_dir`; returns the HTML.

    `progress`, if given, is called as ``progress(description, fraction_done)``; `before_run`
    once the inputs are checked.
    """
    out_dir = Path(out_dir)
    html_path, markdown_path = prepare_outputs(out_dir, ("report.html", "report.md"), force)
    scenario = load_scenario(scenario_path)
    if scenario.options.soil_change == "none":
        raise SoftfallInputError(
            f"model.soil_change = 'none' in {str(scenario_path)!r}: the paper's study compares "
            "constant with changing soil; give 'density-law' or 'reece'")
    if before_run:
        before_run()
    total = 2 + len(heights) * len(gravities) + 4
    done = [0]

    def advance(what=""):
        done[0] += 1
        if progress:
            progress(what, done[0] / total)

    study = run_study(scenario, heights, gravities, advance)
    checks = validation_results(study)
    advance("validation")
    figures = draw_figures(study)
    figures["validation_scm_depth"] = plots.scm_depth(checks["traces"])
    advance("figures")
    images = dict(zip(figures, rendered([figure for figure, _ in figures.values()]),
                      strict=True))
    sections, tables = sections_of(study, checks)
    warnings = density_warnings(study.runs.changing, "changing") + study.log.of(
        *study.log.entries)
    title = "softfall: the paper's figures, tables and claims, reproduced and validated"
    label = stamp(scenario_path)
    pngs = {stem: png for stem, (png, _) in images.items()}
    files = {html_path: render_html(sections, pngs, title, label, warnings).encode(),
             markdown_path: render_markdown(sections, title, label, warnings).encode()}
    for stem, (_, data) in figures.items():
        folder = out_dir / "figures"
        files[folder / f"{stem}.png"], files[folder / f"{stem}.svg"] = images[stem]
        files[folder / f"{stem}.csv"] = data.to_csv(index=False).encode()
    for name, table in tables.items():
        files[out_dir / "tables" / f"{name}.csv"] = table.to_csv(index=False).encode()
    write_set({path: lambda target, content=content: Path(target).write_bytes(content)
               for path, content in files.items()})  # all or nothing under the final names
    advance("written")
    return html_path


def validation_results(study: Study) -> dict:
    log = study.log
    scm_table, traces = validation.scm_comparison(log)
    runs = {"constant": study.runs.constant, "changing": study.runs.changing,
            **{f"law {k}": v for k, v in study.by_law.items()},
            **{f"memory {k}": v for k, v in study.by_memory.items()}}
    distinct = {id(result): name for name, result in reversed(runs.items())}
    energy = [{"run": name, "energy residual [-]": result.energy_residual,
               "termination": result.termination} for name, result in runs.items()
              if distinct[id(result)] == name]
    return {"engines": validation.engines_agree(study.scenario, log),
            "closed": validation.closed_forms(study.scenario, study.runs.changing, log),
            "energy": pd.DataFrame(energy),
            "scm": scm_table, "agreement": validation.scm_agreement(scm_table),
            "traces": traces}

