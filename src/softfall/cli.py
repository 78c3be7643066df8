"""The ``softfall`` command line: ``run`` a scenario, reproduce the ``paper``, ``sweep`` many
cases, ``fit`` soil parameters to plate tests, ``synth-bevameter`` readings, list ``soils``.

Bad input exits with status 2 and one line naming the field, the value and what is allowed;
outputs are never overwritten without ``--force``.
"""

import contextlib
import functools
import importlib
import math
import signal
import sys
import warnings
from pathlib import Path

import click
import pandas as pd
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from .errors import (
    ContactAngleWarning,
    CutShortWarning,
    ExtrapolationWarning,
    SoftfallInputError,
    UnloadingLineWarning,
)
from .outputs import InterruptedAfterWriting, prepare_outputs, write_set
from .rules import RULES
from .scaleout import chunk_option, scheduler_option

#: Wide enough for the per-fall table when the output is a file or a pipe.
PIPE_WIDTH = 160
#: Standard output: tables and results, with no markup (names, paths and units that users
#: wrote, like "[/b]" or "[m]", are shown as they are). Standard error's lines mark their
#: kind ("error:") and escape what they quote.
console = Console(markup=False)
errors = Console(stderr=True)
if not console.is_terminal:
    console = Console(width=PIPE_WIDTH, markup=False)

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


#: softfall's own warnings (a fitted law used outside its range, the contact past 45 degrees,
#: Wong's line raised): a command prints each as one line, as it does its other messages.
OWN_WARNINGS = (ContactAngleWarning, CutShortWarning, ExtrapolationWarning, UnloadingLineWarning)


def say_error(message: str) -> None:
    """One line on stderr: ``error: message``."""
    errors.print(f"[bold red]error:[/] {escape(message)}", highlight=False, soft_wrap=True)


def say_warning(message: str) -> None:
    """One line on stderr: ``warning: message``."""
    errors.print(f"[yellow]warning:[/] {escape(message)}", highlight=False, soft_wrap=True)


def _shown_as_one_line(show):
    """warnings.showwarning that prints softfall's own warnings by :func:`say_warning` (not as
    Python's two lines with a source path) and passes the others to `show`."""

    def showwarning(message, category, filename, lineno, file=None, line=None):
        if issubclass(category, OWN_WARNINGS):
            say_warning(str(message))
        else:
            show(message, category, filename, lineno, file, line)

    return showwarning


def clean_errors(command):
    """Turn SoftfallInputError into one line on stderr and exit status 2, without traceback;
    Ctrl-C into one line and exit status 130 (its work cancelled, temporary files removed on
    the way out: nothing is left under an output's final name); softfall's own warnings into
    one line each."""

    @functools.wraps(command)
    def wrapper(*args, **kwargs):
        try:
            with warnings.catch_warnings():
                for category in OWN_WARNINGS:  # (shown once each, whatever the filters say)
                    warnings.simplefilter("default", category)
                warnings.showwarning = _shown_as_one_line(warnings.showwarning)
                return command(*args, **kwargs)
        except SoftfallInputError as error:
            say_error(str(error))
            sys.exit(2)
        except KeyboardInterrupt as interrupt:
            say_interrupted(after_writing=isinstance(interrupt, InterruptedAfterWriting))
            sys.exit(130)

    return wrapper


def say_interrupted(after_writing: bool = False) -> None:
    done = ("its outputs had been written whole (the Ctrl-C came as they were put in place)"
            if after_writing else "no output was written")
    errors.print(f"[yellow]interrupted:[/] stopped; {done}", highlight=False, soft_wrap=True)


@contextlib.contextmanager
def stopped_study(store: Path):
    """Ctrl-C in a study that streams into `store`: one line saying that it resumes (exit 130);
    the chunks written stay in the store."""
    try:
        yield
    except KeyboardInterrupt:
        if not store.exists():
            raise
        errors.print(f"[yellow]interrupted:[/] stopped; {escape(str(store))} keeps the cases "
                     "done: run the same command with --resume to continue", highlight=False,
                     soft_wrap=True)
        sys.exit(130)


@contextlib.contextmanager
def case_progress(total: int):
    """A progress bar of cases done (on a terminal only): yields ``progress(done)``."""
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    with Progress(BarColumn(), MofNCompleteColumn(), TimeElapsedColumn(), console=errors,
                  transient=True, disable=not errors.is_terminal) as bar:
        task = bar.add_task("cases", total=total)
        yield lambda done: bar.update(task, completed=done)


class OneLineGroup(click.Group):
    """Click's group, but a usage error is one line (exit 2), and so is a Ctrl-C outside a
    command (exit 130)."""

    def main(self, *args, **kwargs):
        kwargs["standalone_mode"] = False
        try:
            code = super().main(*args, **kwargs)
        except click.UsageError as error:
            hint = f" (see '{error.ctx.command_path} --help')" if error.ctx else ""
            say_error(error.format_message().replace("\n", " ") + hint)
            sys.exit(2)
        except click.ClickException as error:
            say_error(error.format_message())
            sys.exit(error.exit_code)
        except (KeyboardInterrupt, click.exceptions.Abort) as interrupt:
            say_interrupted(after_writing=isinstance(interrupt, InterruptedAfterWriting))
            sys.exit(130)
        sys.exit(code or 0)


@click.group(cls=OneLineGroup, context_settings={"help_option_names": ["-h", "--help"]})
@click.version_option(package_name="softfall")
def main():
    """Predict what happens when a rover's wheel falls onto soft soil, again and again.

    Run 'softfall COMMAND --help' for a command's options.
    """


def softfall_command() -> None:
    """The ``softfall`` command (its console script, ``python -m softfall``): :func:`main`.
    Once that has ended, a Ctrl-C while the interpreter exits (up to a second) is ignored: the
    work is done, and Python would die of it silently, or print it from an exit handler.

    A Ctrl-C handled here (exit status 130) may have been raised inside a string that a
    library runs with ``exec`` or ``eval`` (scipy.stats builds its distributions so). CPython
    (3.10 to 3.13) then marks the interrupt as unhandled, whatever caught it, and under
    ``python -m`` ends the process by SIGINT instead of the status given. Running an empty
    string clears the mark (the run of a string sets it anew, in ``run_eval_code_obj``)."""
    try:
        main()
    finally:
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        exec("", {})  # (see above)


def load_fast_engine() -> None:
    """Load the compiled engine; the first run after installing compiles it, and says so (also
    when the output is not a terminal: a newcomer should not wait on a silent command)."""
    from .fast import load_engine

    with errors.status("loading the fast engine (compiling it, the first time)"):
        load_engine(announce=lambda line: errors.print(line, highlight=False))


def fall_table(falls, title: str) -> Table:
    """The per-fall table as a rich Table, in readable units."""
    table = Table(title=title, title_justify="left")
    for _, label, unit, _ in SHOWN_COLUMNS:
        table.add_column(f"{label}\n[{unit}]" if unit else label, justify="right")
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


@main.command(short_help="Simulate a scenario; print and save its falls.")
@click.argument("scenario", type=click.Path(path_type=Path))
@click.option("--out", "out_dir", type=click.Path(path_type=Path),
              help="Folder to write falls.csv, timeseries.csv, energy.csv and result.nc into.")
@click.option("--force", is_flag=True, help="Overwrite existing output files.")
@click.option("--engine", type=click.Choice(["fast", "reference"]), default="fast",
              show_default=True, help="The compiled fast engine or the scipy reference engine.")
@clean_errors
def run(scenario, out_dir, force, engine):
    """Simulate SCENARIO (a TOML file) and print the per-fall table and the energy residual."""
    from .results import RESULT_FILES
    from .scenario import load_scenario
    from .simulate import simulate

    with warnings.catch_warnings(record=True) as loading:  # (shown with the run's, below)
        warnings.simplefilter("always", ExtrapolationWarning)
        loaded = load_scenario(scenario)
    for caught in loading:
        if not issubclass(caught.category, ExtrapolationWarning):
            warnings.showwarning(caught.message, caught.category, caught.filename, caught.lineno)
    if out_dir is not None:
        prepare_outputs(out_dir, RESULT_FILES, force)
    if engine == "fast":
        from .fast import check_run_lengths, parameters_of

        check_run_lengths(parameters_of(loaded)[None, :], lambda _: "run")  # (before compiling)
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
        say_warning(message)
    for message in dict.fromkeys(str(caught.message) for caught in loading
                                 if issubclass(caught.category, ExtrapolationWarning)):
        if not any(said.endswith(message) for said in result.warnings):  # (said of fall 1)
            say_warning(message)
    if out_dir is not None:
        written = result.save(out_dir, force=force)
        console.print("wrote " + ", ".join(str(p) for p in written), highlight=False)


@main.command(short_help="Reproduce the paper in one report.")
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

    from .report import build_report

    # (redrawn at each step, not by a thread: the report forks its figures' renderers, which
    # it does only where no other thread runs)
    bar = Progress(TextColumn("{task.description:<40}"), BarColumn(), TimeElapsedColumn(),
                   console=errors, transient=True, disable=not errors.is_terminal,
                   auto_refresh=False)
    task = bar.add_task("paper report", total=1.0)

    def start():  # once the inputs are checked: no progress is shown for a refusal
        load_fast_engine()
        bar.start()

    try:
        report = build_report(scenario_path, out_dir, force=force, before_run=start,
                              progress=lambda what, done: bar.update(
                                  task, completed=done, description=what, refresh=True))
    finally:
        bar.stop()
    console.print(f"wrote {report} (open it in a browser), {out_dir / 'report.md'}, and the "
                  f"data of every figure and table under {out_dir}", highlight=False)


@main.command(short_help="Run a sweep of many cases.")
@click.argument("spec", type=click.Path(path_type=Path))
@click.option("--out", "out_dir", type=click.Path(path_type=Path), default=Path("sweep-out"),
              show_default=True, help="Folder to write sweep.zarr (the cases, as they finish), "
              "sweep.nc and heatmap.png into.")
@click.option("--force", is_flag=True, help="Overwrite existing outputs (and start over).")
@scheduler_option
@chunk_option
@clean_errors
def sweep(spec, out_dir, force, scheduler, resume, chunk_cases):
    """Run the cases of a sweep SPEC (TOML) on the fast engine, in parallel."""
    from .sweep import plan_sweep, run_sweep

    plan = plan_sweep(spec, out_dir, force, resume)
    load_fast_engine()
    with stopped_study(plan.store), case_progress(len(plan.cases)) as progress:
        dataset = run_sweep(plan, progress=progress, scheduler=scheduler,
                            chunk_cases=chunk_cases)
    failed = int((dataset["error"] > 0).sum())
    console.print(f"{len(plan.cases)} cases, {failed} stopped on an error; wrote "
                  + ", ".join(str(p) for p in [plan.store, *plan.targets]), highlight=False)


@main.command(short_help="Fit soil parameters to plate-sinkage tests.")
@click.argument("data", type=click.Path(path_type=Path))
@click.option("--model", type=click.Choice(["bekker", "upadhyaya", "reece", "wong", "all"]),
              default="bekker", show_default=True, help="What to fit (Bekker always is).")
@click.option("--out", "out_dir", type=click.Path(path_type=Path), default=Path("fit-out"),
              show_default=True, help="Folder for soil.toml, fit.png, summary.csv and "
              "soil-covariance.csv (Bekker's estimates and their covariance).")
@click.option("--cohesion", type=float, default=0.0, show_default=True,
              help="Soil cohesion [Pa], for Reece's form and the soil file.")
@click.option("--unit-weight", type=float, default=0.0, show_default=True,
              help="Soil unit weight [N/m^3], for Reece's form.")
@click.option("--force", is_flag=True, help="Overwrite existing outputs.")
@clean_errors
def fit(data, model, out_dir, cohesion, unit_weight, force):
    """Fit soil parameters to plate-sinkage (bevameter) tests in DATA (CSV)."""
    from . import fit as fitting

    cohesion = RULES["cohesion"].check("--cohesion", cohesion)
    unit_weight = RULES["unit_weight"].check("--unit-weight", unit_weight)
    targets = prepare_outputs(out_dir, ("soil.toml", "fit.png", "summary.csv",
                                        fitting.COVARIANCE_FILE), force)
    table = fitting.read_plate_tests(data)
    models, skipped = fitting.MODELS if model == "all" else (model,), []
    if model == "all" and not (cohesion > 0 and unit_weight > 0):
        models = tuple(m for m in models if m != "reece")
        skipped.append("Reece's form skipped: it needs --cohesion and --unit-weight")
    if model == "all" and not (table["branch"] == "unloading").any():
        models = tuple(m for m in models if m != "wong")
        skipped.append("Wong's moduli skipped: the data have no unloading branches")
    fits = fitting.fit_all(table, models, cohesion, unit_weight)
    for note in skipped:  # (once the fits stand: a refusal is the one line)
        errors.print(f"[yellow]note:[/] {note}", highlight=False)
    summary = pd.concat([f.table() for f in fits.values()], ignore_index=True)
    shown = Table(title=f"fits to {data}", title_justify="left")
    for column in ("model", "parameter", "value", "standard error", "unit", "R^2"):
        shown.add_column(column)
    for _, row in summary.iterrows():
        shown.add_row(row["model"], row["parameter"], f"{row['value']:.6g}",
                      f"{row['standard error']:.3g}", row["unit"], f"{row['R^2']:.5f}")
    console.print(shown)
    for result in fits.values():
        for message in result.warnings:
            say_warning(message)
    text = fitting.soil_file_text(fits["bekker"], Path(data).name, cohesion, fits.get("wong"))
    figure = fitting.plot_fits(table, fits["bekker"])
    covariance = fitting.covariance_table(fits["bekker"])
    write_set({targets[0]: lambda p: Path(p).write_text(text),
               targets[1]: lambda p: figure.savefig(p, dpi=120, format="png"),
               targets[2]: lambda p: summary.to_csv(p, index=False),
               targets[3]: lambda p: covariance.to_csv(p, index=False)})
    console.print("wrote " + ", ".join(str(t) for t in targets), highlight=False)


@main.command("synth-bevameter", short_help="Write synthetic plate-sinkage readings.")
@click.option("--soil", "soil_name", default="lete-sand", show_default=True,
              help="Built-in soil set to generate readings from.")
@click.option("--sizes", default="0.05,0.2", show_default=True,
              help="Plate sizes [m], comma-separated (widths, or diameters if --circular).")
@click.option("--circular", is_flag=True, help="Circular plates (sizes are diameters).")
@click.option("--noise", type=float, default=0.03, show_default=True,
              help="Relative (lognormal) noise on pressure.")
@click.option("--seed", type=int, default=0, show_default=True,
              help="Seed of the noise's random draws.")
@click.option("--unload-at", default="", help="Sinkages [m] to unload and reload at, "
              "comma-separated (needs --k0 and --kua).")
@click.option("--k0", type=float, default=None, help="Wong's k_0 [N/m^3] for the unloading.")
@click.option("--kua", type=float, default=None, help="Wong's k_uA [N/m^4] for the unloading.")
@click.option("--out", "out_file", type=click.Path(path_type=Path), required=True,
              help="CSV file to write the readings into.")
@click.option("--force", is_flag=True, help="Overwrite an existing file.")
@clean_errors
def synth_bevameter(soil_name, sizes, circular, noise, seed, unload_at, k0, kua, out_file,
                    force):
    """Write synthetic plate-sinkage readings of a known soil, with noise (testing, teaching)."""
    from dataclasses import replace

    from .fit import synthetic_plate_tests
    from .outputs import write_atomically
    from .soils import get_soil

    soil = get_soil(soil_name)
    plate_sizes = _numbers("--sizes", sizes, RULES["plate_size"])
    if not plate_sizes:
        raise SoftfallInputError(f"--sizes {sizes!r}: give one or more plate sizes [m]")
    turns = _numbers("--unload-at", unload_at, RULES["plate_size"])
    noise = RULES["noise"].check("--noise", noise)
    seed = int(RULES["seed"].check("--seed", seed))
    if turns:
        if k0 is None or kua is None:
            raise SoftfallInputError("--unload-at needs --k0 and --kua (Wong's moduli)")
        soil = replace(soil, wong_k0=RULES["wong_k0"].check("--k0", k0),
                       wong_kuA=RULES["wong_kuA"].check("--kua", kua))
    (target,) = prepare_outputs(out_file.parent, (out_file.name,), force)
    frame = synthetic_plate_tests(soil, plate_sizes, "circular" if circular else "rectangular",
                                  noise=noise, seed=seed, unload_at=turns)
    write_atomically(target, lambda p: frame.to_csv(p, index=False))
    console.print(f"wrote {len(frame)} readings of {soil_name!r} to {out_file}",
                  highlight=False)


def _numbers(option: str, text: str, rule) -> list[float]:
    """The comma-separated numbers of an option, each checked by `rule`."""
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise SoftfallInputError(f"{option} {text!r}: must be comma-separated numbers") from None
    return [rule.check(option, value) for value in values]


@main.command(short_help="List soil parameter sets and their sources.")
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
        table.add_column(label, overflow="fold")
    for name, soil in sets.items():
        table.add_row(
            name, f"{soil.n:g}", f"{soil.k_c / 1e3:.4g}", f"{soil.k_phi / 1e3:.6g}",
            f"{soil.cohesion / 1e3:.4g}",
            "-" if soil.density is None else f"{soil.density / 1e3:g}",
            "yes" if soil.has_multipass else "-", "yes" if soil.has_wong else "-",
            soil.source,
        )
    console.print(table)


@main.command(short_help="Explore a scenario live in the browser.")
@click.argument("scenario", type=click.Path(path_type=Path), required=False)
@click.option("--port", type=int, default=5006, show_default=True,
              help="Port to serve the page on.")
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


# --- sensitivity and uq studies -----------------------------------------------------------


def _run_study(spec, out_dir, force, scheduler, resume, chunk_cases, command):
    """Read a study, check its outputs and store, run it on the engine: (study, files, run)."""
    from .scaleout import check_store
    from .study import case_count, read_study
    from .study_outputs import engine_evaluator

    module = importlib.import_module(f"softfall.{command}")
    study = read_study(spec, command)
    targets = prepare_outputs(out_dir, module.FILES, force)
    store = check_store(out_dir / module.STORE, force=force, resume=resume)
    for marginal in study.marginals:
        console.print(f"input {marginal.text}, sampled in [{marginal.low:g}, "
                      f"{marginal.high:g}] (SI)", highlight=False)
    load_fast_engine()
    with stopped_study(store), case_progress(case_count(study)) as progress:
        evaluate = engine_evaluator(study.base, store=store, scheduler=scheduler, resume=resume,
                                    overwrite=force, chunk_cases=chunk_cases, progress=progress)
        result = getattr(module, f"run_{command}")(study, evaluate)
    return result, targets, store


def _say_written(result, targets, store):
    failed = int((result.outputs.isna().any(axis=1)).sum())
    console.print(f"{len(result.cases)} cases ({failed} without every output); wrote "
                  + ", ".join(str(p) for p in [*targets, store]), highlight=False)


@main.command(short_help="Which uncertain inputs drive each output (Sobol', Morris).")
@click.argument("spec", type=click.Path(path_type=Path))
@click.option("--out", "out_dir", type=click.Path(path_type=Path),
              default=Path("sensitivity-out"), show_default=True,
              help="Folder for indices.csv, convergence.csv, summary.csv, the plots and the "
                   "store samples.zarr.")
@click.option("--force", is_flag=True, help="Overwrite existing outputs.")
@scheduler_option
@chunk_option
@clean_errors
def sensitivity(spec, out_dir, force, scheduler, resume, chunk_cases):
    """Global sensitivity of the outputs to the uncertain inputs of a study SPEC (TOML), by
    SALib: Sobol' indices (S1, ST, S2, 95 % bootstrap intervals) or Morris screening."""
    from .sensitivity import ranking, write_sensitivity

    result, targets, store = _run_study(spec, out_dir, force, scheduler, resume, chunk_cases,
                                        "sensitivity")
    write_sensitivity(result, targets)
    console.print("inputs independent (Sobol' and Morris assume it); lifted_out: indices of "
                  "its 0/1 indicator, its mean (summary.csv) the probability", highlight=False)
    for line in ranking(result):
        console.print(line, highlight=False, soft_wrap=True)
    for message in result.notes:
        say_warning(message)
    _say_written(result, targets, store)


@main.command(short_help="Carry input uncertainty to the outputs (Monte Carlo, QMC).")
@click.argument("spec", type=click.Path(path_type=Path))
@click.option("--out", "out_dir", type=click.Path(path_type=Path), default=Path("uq-out"),
              show_default=True,
              help="Folder for statistics.csv, exceedance.csv, distributions.png and the store "
                   "samples.zarr.")
@click.option("--force", is_flag=True, help="Overwrite existing outputs.")
@scheduler_option
@chunk_option
@clean_errors
def uq(spec, out_dir, force, scheduler, resume, chunk_cases):
    """Propagate the input distributions of a study SPEC (TOML) through the engine:
    percentiles, distributions and probabilities of exceeding thresholds."""
    from .uq import write_uq

    result, targets, store = _run_study(spec, out_dir, force, scheduler, resume, chunk_cases,
                                        "uq")
    write_uq(result, targets)
    if result.study.correlation is not None:
        console.print("correlated inputs: Gaussian copula", highlight=False)
    for row in result.statistics.itertuples():
        percentiles = ", ".join(f"{column} {getattr(row, column):.4g}"
                                for column in result.statistics.columns
                                if column.startswith("p"))
        console.print(f"{row.output}{f' ({row.variant})' if row.variant else ''} [{row.unit}]: "
                      f"mean {row.mean:.4g}, sd {row.sd:.3g}, {percentiles}", highlight=False)
    for row in result.exceedance.itertuples():
        unit = "" if row.unit == "1" else f" {row.unit}"
        console.print(f"P({row.output} > {row.threshold:g}{unit})"
                      f"{f' ({row.variant})' if row.variant else ''} = "
                      f"{row.probability:.4g}, 95 % interval [{row.low:.4g}, {row.high:.4g}] "
                      f"({row.exceeding} of {row.cases})", highlight=False)
    _say_written(result, targets, store)
