"""``softfall explore``: the model in the browser, redrawn at every change (Panel, Bokeh).

A thin layer over the public API: the page's inputs are the tables of a scenario TOML file
(:func:`softfall.scenario_from_dict` reads and checks them, :func:`softfall.simulate` runs
them), its plots and table read only the :class:`softfall.SimulationResult`. A value softfall
refuses is shown as a message on the page; the plots keep the last good result.
"""

import errno
import io
import logging
import re
import socket
import warnings
from pathlib import Path

import numpy as np
import panel as pn
from bokeh.models import ColumnDataSource, Range1d
from bokeh.plotting import figure

from .cli import SHOWN_COLUMNS
from .errors import SoftfallInputError
from .rules import FINITE, RULES
from .scenario import (
    _DROP,
    _ENVIRONMENT,
    _MODEL,
    _ROVER,
    _RUN,
    _WHEEL,
    GRAVITY,
    MEMORIES,
    WIDE_CONTACT,
    load_scenario,
    scenario_from_dict,
    scenario_to_dict,
    scenario_toml,
    soil_table,
)
from .simulate import simulate
from .soil_change import DENSITY_LAW_RANGE, STIFFNESS_UPDATES
from .soils import SOIL_QUANTITIES, builtin_soils
from .units import UNITS
from .wheel_force import FORCE_LAWS

#: The page's number inputs, by TOML section: (field, unit it is shown and written in).
NUMBER_INPUTS = {
    "rover": (("sprung_mass", "kg"), ("unsprung_mass", "kg"),
              ("suspension_stiffness", "N/m"), ("suspension_damping", "N s/m")),
    "wheel": (("radius", "m"), ("width", "m")),
    "soil": (("n", "-"), ("k_c", "kN/m^(n+1)"), ("k_phi", "kN/m^(n+2)"), ("cohesion", "Pa"),
             ("density", "kg/m^3"), ("friction_angle", "deg"), ("moisture", "-"),
             ("diameter_exponent", "-"), ("multipass_k1", "-"), ("multipass_k2", "-"),
             ("multipass_k3", "-"), ("wong_k0", "N/m^3"), ("wong_kuA", "N/m^4")),
    "drop": (("height", "m"),),
    "environment": (("gravity", "m/s^2"),),
    "model": (("slip", "-"),),
    "run": (("t_end", "s"), ("rtol", "-")),
}
#: Kind of unit and rule of each number input, as the scenario reader checks them.
SCHEMAS = {"rover": _ROVER, "wheel": _WHEEL, "soil": SOIL_QUANTITIES, "drop": _DROP,
           "environment": _ENVIRONMENT, "model": _MODEL, "run": _RUN}
#: Where a law is taken as valid, beside the rule the reader checks (softfall.rules).
EXTRA_RANGES = {
    ("soil", "density"): "law fitted {:g}-{:g}".format(*DENSITY_LAW_RANGE),
    ("soil", "k_c"): "from the law if moduli = density-law",
    ("soil", "k_phi"): "from the law if moduli = density-law",
}
#: The page's choices, by TOML section: field -> allowed values.
CHOICES = {
    "soil": {"moduli": ("given", "density-law")},
    "model": {"force_law": tuple(FORCE_LAWS), "memory": tuple(MEMORIES),
              "soil_change": tuple(STIFFNESS_UPDATES), "wide_contact": WIDE_CONTACT},
}
SCENARIO_SOIL = "the scenario's own soil"
CASES = {"current": dict(line_dash="solid", alpha=1.0), "pinned": dict(line_dash="dashed",
                                                                     alpha=0.6)}
#: A name browsers may reach the page by, as Bokeh matches it: a host name or IPv4 address, any
#: dot-separated part of it ``*``, and a port or ``*`` after a colon if wanted.
ORIGIN = re.compile(r"(\*|[A-Za-z0-9-]+)(\.(\*|[A-Za-z0-9-]+))*(:(?P<port>\*|\d{1,5}))?")
log = logging.getLogger(__name__)


def _factor(section: str, field: str, unit: str) -> float:
    return UNITS[SCHEMAS[section][field][0]][unit]


def _number_input(section: str, field: str, unit: str) -> pn.widgets.FloatInput:
    rule = RULES[SCHEMAS[section][field][1]]
    limits = [rule.describe() if rule != FINITE else "", EXTRA_RANGES.get((section, field), "")]
    limits = "; ".join(text for text in limits if text)
    label = f"{field} [{unit}]" + (f"  ({limits})" if limits else "")
    return pn.widgets.FloatInput(name=label, value=None, width=260)


def _series_sources():
    """Data sources of the plots, per case: the time series and k_z per fall."""
    return {case: {"series": ColumnDataSource(dict(t=[], z_s=[], z_us=[], force=[], sinkage=[]),
                                              name=f"{case}-series"),
                   "falls": ColumnDataSource(dict(fall=[], k_z=[]), name=f"{case}-falls")}
            for case in CASES}


def _draw(plot, method: str, label: str, source, **glyph):
    """Draw a glyph of `source` with its legend entry on a data-free twin of the same look.

    A Bokeh legend redraws its entries (new canvases and page elements) whenever any model its
    renderers reach changes, and painting a glyph changes its view; with the entries on twins
    that hold no data and reach no other model, a new result repaints the plots only. The
    server passes the twin's visibility on to the glyph, so clicking an entry still hides it.
    """
    renderer = getattr(plot, method)(source=source, **glyph)
    empty = ColumnDataSource({glyph[key]: [] for key in ("x", "y", "top") if key in glyph})
    twin = getattr(plot, method)(**glyph, source=empty, legend_label=label)
    twin.on_change("visible", lambda _, __, visible: setattr(renderer, "visible", visible))
    return renderer


def _plots(sources, energy):
    """Figs. 10, 12, 14 and 8 of the paper and the energy audit, drawn from `sources`."""
    def new(title, x, y):  # axes fitted to the data by the server (Explorer.fit_axes)
        return figure(title=title, x_axis_label=x, y_axis_label=y, width=470, height=280,
                      tools="pan,wheel_zoom,box_zoom,reset,save", x_range=Range1d(0, 1),
                      y_range=Range1d(0, 1))

    displacement = new("Fig. 10: displacements (down positive)", "time [s]", "z [mm]")
    force_time = new("Fig. 12: soil force", "time [s]", "soil force [N]")
    force_sinkage = new("Fig. 14: soil force against sinkage", "sinkage [mm]", "soil force [N]")
    k_z = new("Fig. 8: k_z at each fall", "fall", "k_z [kN/m^(n+1/2)]")
    for case, style in CASES.items():
        series = sources[case]["series"]
        _draw(displacement, "line", f"body, {case}", series, x="t", y="z_s", color="#1f77b4",
              **style)
        _draw(displacement, "line", f"wheel, {case}", series, x="t", y="z_us", color="#ff7f0e",
              **style)
        _draw(force_time, "line", case, series, x="t", y="force", color="#d62728", **style)
        _draw(force_sinkage, "line", case, series, x="sinkage", y="force", color="#d62728",
              **style)
        _draw(k_z, "vbar", case, sources[case]["falls"], x="fall", top="k_z", width=0.38,
              color="#2ca02c" if case == "current" else "gray")
    audit = new("energy audit (current case)", "time [s]", "energy [J]")
    audit.width = 600
    for term, color in zip(("kinetic", "spring", "gravity", "soil_work", "damper_work",
                            "impact_loss", "total"),
                           ("#1f77b4", "#ff7f0e", "#2ca02c", "#d62728", "#9467bd", "#8c564b",
                            "black"), strict=True):
        _draw(audit, "line", term, energy, x="t", y=term, color=color)
    for plot in (displacement, force_time, force_sinkage, k_z, audit):
        plot.legend.location = "top_right"
        plot.legend.click_policy = "hide"
        plot.legend.label_text_font_size = "8pt"
    audit.add_layout(audit.legend[0], "right")
    return displacement, force_time, force_sinkage, k_z, audit


def _fit(axis: Range1d, values: list) -> None:
    """Span `values` (arrays; NaN left out) with 5 % to spare each side, as Bokeh's automatic
    ranges do by default; reset returns there too."""
    finite = np.concatenate([np.asarray(v, dtype=float).ravel() for v in values])
    finite = finite[np.isfinite(finite)]
    low, high = (finite.min(), finite.max()) if finite.size else (0.0, 1.0)
    margin = 0.05 * (high - low) if high > low else max(abs(low), 1.0) * 0.05
    axis.update(start=low - margin, end=high + margin, reset_start=low - margin,
                reset_end=high + margin)


def _series_data(result) -> dict:
    """The time series in the plots' units; sinkage blank in flight, so Fig. 14 shows falls."""
    series = result.timeseries
    in_soil = (series["stage"] != "pull-out").to_numpy()
    return dict(t=series["time [s]"].to_numpy(), z_s=series["z_s [m]"].to_numpy() * 1e3,
                z_us=series["z_us [m]"].to_numpy() * 1e3,
                force=series["soil_force [N]"].to_numpy(),
                sinkage=np.where(in_soil, series["sinkage [m]"].to_numpy() * 1e3, np.nan))


def _falls_data(result, offset: float) -> dict:
    falls = result.falls
    return dict(fall=falls["fall"].to_numpy() + offset,
                k_z=falls["k_z [N/m^(n+1/2)]"].to_numpy() / 1e3)


def fall_table(falls):
    """The per-fall table in the units and precision of ``softfall run``."""
    import pandas as pd

    shown = {}
    for column, label, unit, factor in SHOWN_COLUMNS:
        values = falls[column]
        header = f"{label} [{unit}]" if unit else label
        shown[header] = (values.astype(int).astype(str) if column == "fall" else
                         values.map(lambda v, f=factor: "-" if v != v else f"{v * f:.4g}"))
    return pd.DataFrame(shown)


def _flatten(tables: dict) -> dict:
    """``{"rover.sprung_mass [kg]": 40.0, "name": "paper", ...}`` from a scenario's tables."""
    flat = {}
    for section, table in tables.items():
        if isinstance(table, dict):
            flat.update({f"{section}.{key}": value for key, value in table.items()})
        else:
            flat[section] = table
    return flat


class Explorer:
    """One browser session's page: inputs, the last good result, a pinned one, plots, table."""

    def __init__(self, scenario):
        self.soils = {SCENARIO_SOIL: scenario.soil, **builtin_soils()}
        self.numbers = {(section, field): (_number_input(section, field, unit), unit)
                        for section, fields in NUMBER_INPUTS.items() for field, unit in fields}
        self.choices = {(section, field): pn.widgets.Select(name=field, options=list(allowed),
                                                            width=260)
                        for section, fields in CHOICES.items()
                        for field, allowed in fields.items()}
        self.name = pn.widgets.TextInput(name="name", width=260)
        self.gravity_scaling = pn.widgets.Checkbox(name="reece_gravity_scaling")
        self.max_falls = pn.widgets.IntInput(name="max_falls  (>= 1)", width=260)
        self.soil_menu = pn.widgets.Select(name="soil set (fills the soil's fields)",
                                           options=list(self.soils), width=260)
        self.body_menu = pn.widgets.Select(name="body (fills gravity)",
                                           options=["-", *GRAVITY], width=260)
        self.message = pn.pane.Alert("", alert_type="danger", visible=False, name="message")
        self.warning_list = pn.pane.Alert("", alert_type="warning", visible=False)
        self.summary = pn.pane.Markdown("")
        self.table = pn.pane.DataFrame(None, index=False, sizing_mode="stretch_width")
        self.sources = _series_sources()
        self.energy = ColumnDataSource(name="energy")
        self.figures = _plots(self.sources, self.energy)
        self.current = self.pinned = None
        self.soil_text = {}
        self._filling = False
        self.fill(scenario_to_dict(scenario))
        self.soil_menu.param.watch(lambda event: self.choose_soil(event.new), "value")
        self.choices["soil", "moduli"].param.watch(self._moduli_chosen, "value")
        self._moduli_chosen()
        self.body_menu.param.watch(lambda event: self.choose_body(event.new), "value")
        for widget in [*self._inputs(), self.soil_menu, self.body_menu]:
            widget._debounce = 0  # Panel waits 50 ms after a browser's change before handling it
        for widget in self._inputs():
            widget.param.watch(lambda event: self.update(), "value")
        self.update()

    def _inputs(self):
        return ([w for w, _ in self.numbers.values()] + list(self.choices.values())
                + [self.name, self.gravity_scaling, self.max_falls])

    # --- inputs <-> the tables of a scenario file ---------------------------------------------

    def tables(self) -> dict:
        """The scenario file's tables as the inputs now stand (units in the keys)."""
        tables = {section: {} for section in NUMBER_INPUTS}
        density_law = self.choices["soil", "moduli"].value == "density-law"
        for (section, field), (widget, unit) in self.numbers.items():
            if widget.value is not None and not (density_law and field in ("k_c", "k_phi")):
                tables[section][f"{field} [{unit}]"] = widget.value
        for (section, field), widget in self.choices.items():
            tables[section][field] = widget.value
        tables["soil"].update(self.soil_text)
        tables["model"]["reece_gravity_scaling"] = self.gravity_scaling.value
        tables["run"]["max_falls"] = self.max_falls.value
        return {"name": self.name.value, **tables}

    def fill(self, tables: dict) -> None:
        """Set the inputs of every section in `tables` (TOML tables, SI keys) without rerunning."""
        self._filling = True
        try:
            for section, table in tables.items():
                if section == "name":
                    self.name.value = table
                    continue
                values = {key.split(" [")[0]: value for key, value in table.items()}
                for (where, field), (widget, unit) in self.numbers.items():
                    if where == section:
                        value = values.get(field)
                        widget.value = None if value is None else value / _factor(where, field,
                                                                                  unit)
                for (where, field), widget in self.choices.items():
                    if where == section:
                        widget.value = values.get(field, "given")
                if section == "soil":
                    self.soil_text = {key: table[key] for key in ("description", "notes", "source")
                                      if key in table}
                if section == "model":
                    self.gravity_scaling.value = values["reece_gravity_scaling"]
                if section == "run":
                    self.max_falls.value = values["max_falls"]
        finally:
            self._filling = False

    def choose_soil(self, name: str) -> None:
        self.fill({"soil": soil_table(self.soils[name])})
        self.update()

    def _moduli_chosen(self, *_) -> None:
        """Under the density law, k_c and k_phi are the law's: shown, not entered."""
        for field in ("k_c", "k_phi"):
            self.numbers["soil", field][0].disabled = (self.choices["soil", "moduli"].value
                                                       == "density-law")

    def choose_body(self, body: str) -> None:
        if body in GRAVITY:
            self.numbers["environment", "gravity"][0].value = GRAVITY[body]

    # --- running and drawing --------------------------------------------------------------------

    def update(self) -> None:
        """Simulate the inputs; on success redraw, on refusal say why and keep the last result."""
        if self._filling:
            return
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                result = simulate(scenario_from_dict(self.tables()))
        except SoftfallInputError as error:
            self._refuse(str(error))
            return
        except Exception as error:  # a page must survive whatever the inputs are
            log.exception("simulation failed")
            self._refuse(f"{type(error).__name__}: {error}")
            return
        self.current = result
        self.draw()

    def _refuse(self, why: str) -> None:
        kept = "the plots and table show the last good result" if self.current else "no result"
        self.message.object = f"**Not simulated:** {why}\n\n({kept})"
        self.message.visible = True

    def pin(self) -> None:
        self.pinned = self.current
        self.draw_pinned()

    def unpin(self) -> None:
        self.pinned = None
        self.draw_pinned()

    def draw_pinned(self) -> None:
        """The pinned case (dashed, grey bars) in the plots, or none; its comparison."""
        series, falls = self.sources["pinned"]["series"], self.sources["pinned"]["falls"]
        with pn.io.hold():
            if self.pinned is None:
                series.data = {column: [] for column in series.data}
                falls.data = {column: [] for column in falls.data}
            else:
                series.data = _series_data(self.pinned)
                falls.data = _falls_data(self.pinned, +0.2)
            self.fit_axes()
            self.summary.object = self._summary()

    def draw(self) -> None:
        """Show the current result in every plot, the table, the audit and the warnings."""
        result = self.current
        with pn.io.hold():
            self.message.visible = False
            self.sources["current"]["series"].data = _series_data(result)
            self.sources["current"]["falls"].data = _falls_data(result, -0.2)
            energy = result.energy
            self.energy.data = {"t": energy["time [s]"].to_numpy(),
                                **{column.split(" [")[0]: energy[column].to_numpy()
                                   for column in energy.columns[1:-1]}}
            self.fit_axes()
            self.table.object = fall_table(result.falls)
            self.warning_list.object = "**Warnings**\n\n" + "\n".join(
                f"- {message}" for message in result.warnings)
            self.warning_list.visible = bool(result.warnings)
            self.summary.object = self._summary()
            soil = result.scenario.soil
            if soil.moduli == "density-law":  # show the law's moduli in their inputs
                self._filling = True
                for field in ("k_c", "k_phi"):
                    widget, unit = self.numbers["soil", field]
                    widget.value = getattr(soil, field) / _factor("soil", field, unit)
                self._filling = False

    def fit_axes(self) -> None:
        """Fit every plot's axes to its data, both cases. Done here rather than by Bokeh's
        automatic ranges, which the page would find only while painting and then paint every
        plot again for."""
        series = [self.sources[case]["series"].data for case in CASES]
        falls = [self.sources[case]["falls"].data for case in CASES]

        def columns(tables, *names):
            return [table[name] for table in tables for name in names]

        in_soil = [np.asarray(table["force"], dtype=float)[np.isfinite(np.asarray(
            table["sinkage"], dtype=float))] for table in series]
        bars = [np.asarray(table["fall"], dtype=float) + side * 0.19 for table in falls
                for side in (-1, 1)]
        displacement, force_time, force_sinkage, k_z, audit = self.figures
        spans = {
            displacement: (columns(series, "t"), columns(series, "z_s", "z_us")),
            force_time: (columns(series, "t"), columns(series, "force")),
            force_sinkage: (columns(series, "sinkage"), in_soil),
            k_z: (bars, [[0.0], *columns(falls, "k_z")]),
            audit: ([self.energy.data["t"]], [self.energy.data[term]
                                               for term in self.energy.data if term != "t"]),
        }
        for plot, (x, y) in spans.items():
            _fit(plot.x_range, x)
            _fit(plot.y_range, y)

    def _summary(self) -> str:
        def line(case, result):
            first = result.falls.iloc[0]
            return (f"**{case}**: {len(result.falls)} falls, ended by {result.termination}; "
                    f"first fall {first['sinkage_max [m]'] * 1e3:.4g} mm deep, "
                    f"{first['force_max [N]']:.4g} N; energy residual "
                    f"{result.energy_residual:.1e} (relative)")

        lines = [line("current", self.current)]
        if self.pinned is not None:
            now = _flatten(scenario_to_dict(self.current.scenario))
            then = _flatten(scenario_to_dict(self.pinned.scenario))
            changed = [f"{key}: {then.get(key)!r} -> {now.get(key)!r}"
                       for key in sorted(set(now) | set(then)) if now.get(key) != then.get(key)]
            lines += [line("pinned (dashed)", self.pinned),
                      "pinned -> current: " + ("; ".join(changed) or "the same inputs")]
        return "\n\n".join(lines)

    # --- downloads and layout -------------------------------------------------------------------

    def downloads(self):
        """Buttons for the last good scenario (TOML) and its results (CSV, NetCDF)."""
        def text(make):
            return lambda: io.BytesIO(make(self.current).encode())

        files = {
            "scenario.toml": text(lambda r: scenario_toml(r.scenario)),
            "falls.csv": text(lambda r: r.falls.to_csv(index=False)),
            "timeseries.csv": text(lambda r: r.timeseries.to_csv(index=False)),
            "energy.csv": text(lambda r: r.energy.to_csv(index=False)),
            "result.nc": lambda: io.BytesIO(bytes(self.current.to_xarray().to_netcdf(
                engine="scipy"))),
        }
        return [pn.widgets.FileDownload(callback=make, filename=name, label=name,
                                        button_type="primary", width=150)
                for name, make in files.items()]

    def layout(self):
        """The page: inputs by TOML section on the left, results on the right."""
        cards = []
        for section in NUMBER_INPUTS:
            widgets = [w for (where, _), (w, _) in self.numbers.items() if where == section]
            widgets += [w for (where, _), w in self.choices.items() if where == section]
            extra = {"soil": [self.soil_menu], "environment": [self.body_menu],
                     "model": [self.gravity_scaling], "run": [self.max_falls]}.get(section, [])
            cards.append(pn.Card(*extra, *widgets, title=f"[{section}]",
                                 collapsed=section == "run", width=290))
        pin = pn.widgets.Button(name="pin this case", button_type="success", width=150)
        pin.on_click(lambda event: self.pin())
        unpin = pn.widgets.Button(name="unpin", width=100)
        unpin.on_click(lambda event: self.unpin())
        displacement, force_time, force_sinkage, k_z, audit = self.figures
        results = pn.Column(
            pn.Row(pin, unpin, *self.downloads()),
            self.message, self.summary,
            pn.Row(pn.pane.Bokeh(displacement), pn.pane.Bokeh(force_time)),
            pn.Row(pn.pane.Bokeh(force_sinkage), pn.pane.Bokeh(k_z)),
            pn.Row(pn.pane.Bokeh(audit), self.warning_list),
            "### Falls", self.table,
        )
        inputs = pn.Column("## softfall explore", self.name, *cards, width=310)
        return pn.Row(inputs, results)


def _checked_port(address: str, port: int) -> int:
    """`port` (for 0, a free one) once listened on at `address` for a moment, or a one-line
    refusal naming ``--port`` or ``--address`` where that cannot be done."""
    if not 0 <= port <= 65535:
        raise SoftfallInputError(f"--port {port}: must be in 0-65535 (0: any free port)")
    try:
        family, _, _, _, where = socket.getaddrinfo(address, port, type=socket.SOCK_STREAM)[0]
    except (socket.gaierror, UnicodeError):
        raise SoftfallInputError(f"--address {address!r}: not an IP address, nor a host name "
                                 "this machine can resolve") from None
    try:
        with socket.create_server(where, family=family) as probe:
            return probe.getsockname()[1]
    except OSError as error:
        if error.errno == errno.EADDRINUSE:
            raise SoftfallInputError(f"--port {port}: already in use on {address}; choose "
                                     "another port, or 0 for any free one") from None
        raise SoftfallInputError(f"--address {address!r} --port {port}: cannot listen there "
                                 f"({error.strerror})") from None


def _check_origin(origin: str) -> str:
    """`origin` (an ``--allow-origin``), or a one-line refusal where it is not a host[:port]."""
    match = ORIGIN.fullmatch(origin)
    if not match or (match["port"] not in (None, "*") and int(match["port"]) > 65535):
        raise SoftfallInputError(f"--allow-origin {origin!r}: must be HOST or HOST:PORT, a host "
                                 "name or IPv4 address (any part may be *) and a port in "
                                 "0-65535 (or *)")
    return origin


def serve(scenario_path=None, port: int = 5006, address: str = "127.0.0.1", show: bool = True,
          allow_origins=()) -> None:
    """Serve the page at ``http://ADDRESS:PORT/`` until interrupted; one page per browser tab.
    Port 0 serves on a free port (the printed address names it).

    `allow_origins` are further ``host:port`` names a browser may reach the page by (needed
    when `address` is not a local one).
    """
    from .fast import load_engine

    port = _checked_port(address, port)
    allow_origins = [_check_origin(origin) for origin in allow_origins]
    default = Path(__file__).resolve().parent / "data" / "scenarios" / "paper.toml"
    scenario = load_scenario(scenario_path or default)
    load_engine()
    origins = [f"127.0.0.1:{port}", f"localhost:{port}", *allow_origins]
    print(f"softfall explore: http://{address}:{port}/ (Ctrl-C to stop)", flush=True)
    pn.serve(lambda: Explorer(scenario).layout(), port=port, address=address, show=show,
             title=f"softfall explore: {scenario.name}", allow_websocket_origin=origins,
             print_url=False)
