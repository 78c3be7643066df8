"""The ``softfall`` command line: ``run`` a scenario, list ``soils``.

Bad input exits with status 2 and one line naming the field, the value and what is allowed;
outputs are never overwritten without ``--force``.
"""

import functools
import math
import sys
import warnings
from pathlib import Path

import click
import pandas as pd
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from .errors import SoftfallInputError

#: Wide enough for the per-fall table when the output is a file or a pipe.
PIPE_WIDTH = 160
console = Console()
errors = Console(stderr=True)
if not console.is_terminal:
    console = Console(width=PIPE_WIDTH)

#: Per-fall columns shown in the terminal, with the unit they are shown in and its factor.
SHOWN_COLUMNS = (
    ("fall", "fall", "", 1.0),
    ("touch_time [s]", "touch", "s", 1.0),
    ("wheel_speed_touch [m/s]", "v_us touch", "m/s", 1.0),
    ("sinkage_max [m]", "sinkage max", "mm", 1e3),
    ("force_max [N]", "force max", "N", 1.0),
    ("work_soil [J]", "work exact", "J", 1.0),
    ("work_triangle [J]", "work Eq.32", "J", 1.0),
    ("dwell_time [s]", "dwell", "ms", 1e3),
    ("liftoff_time [s]", "lift-off", "s", 1.0),
    ("flight_apex [m]", "apex", "mm", 1e3),
    ("k_z [N/m^(n+1/2)]", "k_z", "kN/m^(n+1/2)", 1e-3),
)


def clean_errors(command):
    """Turn SoftfallInputError into one line on stderr and exit status 2, without traceback."""

    @functools.wraps(command)
    def wrapper(*args, **kwargs):
        try:
            return command(*args, **kwargs)
        except SoftfallInputError as error:
            errors.print(f"[bold red]error:[/] {escape(str(error))}", highlight=False,
                         soft_wrap=True)
            sys.exit(2)

    return wrapper


@click.group(context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="softfall")
def main():
    """Predict what happens when a rover's wheel falls onto soft soil, again and again."""


def load_fast_engine() -> None:
    """Load the compiled engine, saying so: the first run after installing compiles it."""
    from .fast import load_engine

    with errors.status("loading the compiled engine (the first time after installing, this "
                       "compiles it: about a minute)"):
        load_engine()


def fall_table(falls, title: str) -> Table:
    """The per-fall table as a rich Table, in readable units."""
    table = Table(title=title, title_justify="left")
    for _, label, unit, _ in SHOWN_COLUMNS:
        table.add_column(escape(f"{label}\n[{unit}]" if unit else label), justify="right")
    for _, row in falls.iterrows():
        cells = []
        for column, _, _, factor in SHOWN_COLUMNS:
            value = row[column]
            if column == "fall":
                cells.append(str(int(value)))
            else:
                cells.append("-" if math.isnan(value) else f"{value * factor:.4g}")
        table.add_row(*cells)
    return table


@main.command()
@click.argument("scenario", type=click.Path(path_type=Path))
@click.option("--out", "out_dir", type=click.Path(path_type=Path),
              help="Folder to write falls.csv, timeseries.csv, energy.csv and result.nc into.")
@click.option("--force", is_flag=True, help="Overwrite existing output files.")
@click.option("--engine", type=click.Choice(["fast", "reference"]), default="fast",
              show_default=True, help="the compiled fast engine or the scipy reference engine.")
@clean_errors
def run(scenario, out_dir, force, engine):
    """Simulate SCENARIO (a TOML file) and print the per-fall table and the energy residual."""
    from .scenario import load_scenario
    from .simulate import simulate

    loaded = load_scenario(scenario)
    if engine == "fast":
        load_fast_engine()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        result = simulate(loaded, engine=engine)
    options = loaded.options
    console.print(fall_table(result.falls, (
        f"{loaded.name}: {len(result.falls)} falls, law {options.force_law!r}, memory "
        f"{options.memory!r}, soil change {options.soil_change!r}")))
    console.print(f"ended by: {result.termination}   energy residual: "
                  f"{result.energy_residual:.2e} (relative)")
    for message in result.warnings:
        errors.print(f"[yellow]warning:[/] {escape(message)}", highlight=False, soft_wrap=True)
    if out_dir is not None:
        written = result.save(out_dir, force=force)
        console.print("wrote " + ", ".join(str(p) for p in written), highlight=False)


@main.command()
@click.option("--scenario", "scenario_path", type=click.Path(path_type=Path),
              default=Path(__file__).resolve().parent / "data" / "scenarios" / "paper.toml",
              show_default="the bundled examples/paper.toml",
              help="The paper scenario to run (constant and changing soil are both run).")
@click.option("--out", "out_dir", type=click.Path(path_type=Path), default=Path("paper-report"),
              show_default=True, help="Folder to write report.html, report.md and the data into.")
@click.option("--force", is_flag=True, help="Overwrite an existing report.")
@clean_errors
def paper(scenario_path, out_dir, force):
    """Reproduce the paper's figures, tables and claims in one report (HTML and Markdown)."""
    from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn

    from .report import build_report, refuse_clobber

    refuse_clobber(out_dir, force)
    with Progress(TextColumn("{task.description:<40}"), BarColumn(), TimeElapsedColumn(),
                  console=errors) as bar:
        task = bar.add_task("paper report", total=1.0)
        report = build_report(scenario_path, out_dir, force=force,
                              progress=lambda what, done: bar.update(task, completed=done,
                                                                     description=what),
                              before_run=load_fast_engine)
    console.print(f"wrote {report} (open it in a browser), {out_dir / 'report.md'}, and the "
                  f"data of every figure and table under {out_dir}", highlight=False)


@main.command()
@click.argument("spec", type=click.Path(path_type=Path))
@click.option("--out", "out_dir", type=click.Path(path_type=Path), default=Path("sweep-out"),
              show_default=True, help="Folder to write sweep.nc and heatmap.png into.")
@click.option("--force", is_flag=True, help="Overwrite existing outputs.")
@clean_errors
def sweep(spec, out_dir, force):
    """Run the cases of a sweep SPEC (TOML) on the fast engine, in parallel."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    from .sweep import run_sweep

    with Progress(BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(), console=errors) as bar:
        task = bar.add_task("cases", total=100)
        dataset, written = run_sweep(spec, out_dir, force=force, progress=lambda done: bar.update(
            task, completed=100 * done), before_run=load_fast_engine)
    failed = int((dataset["error"] > 0).sum())
    console.print(f"{dataset.sizes['case']} cases, {failed} stopped on an error; wrote "
                  + ", ".join(str(p) for p in written), highlight=False)


@main.command()
@click.argument("data", type=click.Path(path_type=Path))
@click.option("--model", type=click.Choice(["bekker", "upadhyaya", "reece", "wong", "all"]),
              default="bekker", show_default=True, help="What to fit (Bekker always is).")
@click.option("--out", "out_dir", type=click.Path(path_type=Path), default=Path("fit-out"),
              show_default=True, help="Folder for soil.toml, fit.png and summary.csv.")
@click.option("--cohesion", type=float, default=0.0, show_default=True,
              help="Soil cohesion [Pa], for Reece's form and the soil file.")
@click.option("--unit-weight", type=float, default=0.0, show_default=True,
              help="Soil unit weight [N/m^3], for Reece's form.")
@click.option("--force", is_flag=True, help="Overwrite existing outputs.")
@clean_errors
def fit(data, model, out_dir, cohesion, unit_weight, force):
    """Fit soil parameters to plate-sinkage (bevameter) tests in DATA (CSV)."""
    from . import fit as fitting
    from .results import write_atomically

    targets = [out_dir / name for name in ("soil.toml", "fit.png", "summary.csv")]
    for target in targets:
        if target.exists() and not force:
            raise SoftfallInputError(f"output {str(target)!r} exists; refusing to overwrite "
                                     "(use --force)")
    table = fitting.read_plate_tests(data)
    models = fitting.MODELS if model == "all" else (model,)
    if model == "all" and not (cohesion > 0 and unit_weight > 0):
        models = tuple(m for m in models if m != "reece")
        errors.print("[yellow]note:[/] Reece's form skipped: it needs --cohesion and "
                     "--unit-weight", highlight=False)
    if model == "all" and not (table["branch"] == "unloading").any():
        models = tuple(m for m in models if m != "wong")
        errors.print("[yellow]note:[/] Wong's moduli skipped: the data have no unloading "
                     "branches", highlight=False)
    fits = fitting.fit_all(table, models, cohesion, unit_weight)
    summary = pd.concat([f.table() for f in fits.values()], ignore_index=True)
    shown = Table(title=f"fits to {data}", title_justify="left")
    for column in ("model", "parameter", "value", "standard error", "unit", "R^2"):
        shown.add_column(escape(column))
    for _, row in summary.iterrows():
        shown.add_row(row["model"], row["parameter"], f"{row['value']:.6g}",
                      f"{row['standard error']:.3g}", escape(row["unit"]), f"{row['R^2']:.5f}")
    console.print(shown)
    for result in fits.values():
        for message in result.warnings:
            errors.print(f"[yellow]warning:[/] {escape(message)}", highlight=False,
                         soft_wrap=True)
    out_dir.mkdir(parents=True, exist_ok=True)
    text = fitting.soil_file_text(fits["bekker"], Path(data).name, cohesion, fits.get("wong"))
    write_atomically(targets[0], lambda p: Path(p).write_text(text))
    figure = fitting.plot_fits(table, fits["bekker"])
    write_atomically(targets[1], lambda p: figure.savefig(p, dpi=120, format="png"))
    write_atomically(targets[2], lambda p: summary.to_csv(p, index=False))
    console.print("wrote " + ", ".join(str(t) for t in targets), highlight=False)


@main.command("synth-bevameter")
@click.option("--soil", "soil_name", default="lete-sand", show_default=True,
              help="Built-in soil set to generate readings from.")
@click.option("--sizes", default="0.05,0.2", show_default=True,
              help="Plate sizes [m], comma-separated (widths, or diameters if --circular).")
@click.option("--circular", is_flag=True, help="Circular plates (sizes are diameters).")
@click.option("--noise", type=float, default=0.03, show_default=True,
              help="Relative (lognormal) noise on pressure.")
@click.option("--seed", type=int, default=0, show_default=True)
@click.option("--unload-at", default="", help="Sinkages [m] to unload and reload at, "
              "comma-separated (needs --k0 and --kua).")
@click.option("--k0", type=float, default=None, help="Wong's k_0 [N/m^3] for the unloading.")
@click.option("--kua", type=float, default=None, help="Wong's k_uA [N/m^4] for the unloading.")
@click.option("--out", "out_file", type=click.Path(path_type=Path), required=True)
@click.option("--force", is_flag=True, help="Overwrite an existing file.")
@clean_errors
def synth_bevameter(soil_name, sizes, circular, noise, seed, unload_at, k0, kua, out_file,
                    force):
    """Write synthetic plate-sinkage readings of a known soil, with noise (testing, teaching)."""
    from dataclasses import replace

    from .fit import synthetic_plate_tests
    from .results import write_atomically
    from .soils import get_soil

    if out_file.exists() and not force:
        raise SoftfallInputError(f"output {str(out_file)!r} exists; refusing to overwrite "
                                 "(use --force)")
    try:
        plate_sizes = [float(v) for v in sizes.split(",")]
        turns = [float(v) for v in unload_at.split(",") if v.strip()]
    except ValueError:
        raise SoftfallInputError(f"--sizes {sizes!r} / --unload-at {unload_at!r}: must be "
                                 "comma-separated numbers") from None
    soil = get_soil(soil_name)
    if turns:
        if k0 is None or kua is None:
            raise SoftfallInputError("--unload-at needs --k0 and --kua (Wong's moduli)")
        soil = replace(soil, wong_k0=k0, wong_kuA=kua)
    frame = synthetic_plate_tests(soil, plate_sizes, "circular" if circular else "rectangular",
                                  noise=noise, seed=seed, unload_at=turns)
    write_atomically(out_file, lambda p: frame.to_csv(p, index=False))
    console.print(f"wrote {len(frame)} readings of {soil_name!r} to {out_file}",
                  highlight=False)


@main.command()
@click.option("--file", "soil_file", type=click.Path(path_type=Path),
              help="List the sets of this soil file instead of the built-in ones.")
@clean_errors
def soils(soil_file):
    """List soil parameter sets, their moduli and sources."""
    from .soils import builtin_soils, load_soil_file

    sets = load_soil_file(soil_file) if soil_file else builtin_soils()
    table = Table(title="soil parameter sets", title_justify="left")
    for label in ("name", "n\n[-]", "k_c\n[kN/m^(n+1)]", "k_phi\n[kN/m^(n+2)]", "c\n[kPa]",
                  "density\n[g/cm^3]", "multipass", "wong", "source"):
        table.add_column(escape(label), overflow="fold")
    for name, soil in sets.items():
        table.add_row(
            name, f"{soil.n:g}", f"{soil.k_c / 1e3:.4g}", f"{soil.k_phi / 1e3:.6g}",
            f"{soil.cohesion / 1e3:.4g}",
            "-" if soil.density is None else f"{soil.density / 1e3:g}",
            "yes" if soil.has_multipass else "-", "yes" if soil.has_wong else "-",
            soil.source,
        )
    console.print(table)


@main.command()
@click.argument("scenario", type=click.Path(path_type=Path), required=False)
@click.option("--port", type=int, default=5006, show_default=True)
@click.option("--address", default="127.0.0.1", show_default=True,
              help="Where to listen; 0.0.0.0 serves other machines too (with --allow-origin).")
@click.option("--allow-origin", "allow_origins", multiple=True, metavar="HOST:PORT",
              help="A further host:port by which browsers may reach the page (repeatable).")
@click.option("--no-browser", is_flag=True, help="Do not open a browser tab.")
@clean_errors
def explore(scenario, port, address, allow_origins, no_browser):
    """Explore SCENARIO (default: the paper's) in the browser: every input, live plots."""
    from .explore import serve

    serve(scenario, port=port, address=address, show=not no_browser,
          allow_origins=allow_origins)
