"""Checks of softfall against things it does not compute itself: its two engines against each
other, closed forms, the energy audit, and an independent simulator (Project Chrono's SCM
deformable terrain, two rigid-wheel drop tests shipped in ``softfall/data/validation``).
"""

import math
from dataclasses import replace
from importlib import resources

import numpy as np
import pandas as pd
from scipy.linalg import expm
from scipy.optimize import brentq

from .scenario import Options, Rover, Run, Scenario, Wheel
from .soils import Soil

#: The Chrono SCM runs (see ``data/validation/README.md``): file, rover, description.
SCM_GRAVITY = 9.81
SCM_START_SPEED = 2.42611  # [m/s] downward, 1 mm above the surface
SCM_START_GAP = 0.001  # [m]
SCM_END = 2.0  # [s]
#: The wheel alone (run B1) as two 25 kg halves joined by a stiff, critically damped link:
#: its relative mode (period 2.2 ms) is far faster than the contact (about 50 ms).
STIFF_LINK = 1.0e8  # [N/m]
SCM_RUNS = {
    "A1": ("A1_2mass_g9.81_K4e7.csv", Rover(40.0, 10.0, 2.0e4, 200.0),
           "quarter rover, 40 kg above a 10 kg wheel"),
    "B1": ("B1_1mass_g9.81_K4e7.csv",
           Rover(25.0, 25.0, STIFF_LINK, 2.0 * math.sqrt(STIFF_LINK * 12.5)),
           "the 50 kg wheel alone"),
}
#: SCM's soil: dry sand (Wong), its elastic unloading stiffness K as Wong's k_0 with k_uA = 0.
SCM_SOIL = Soil(name="scm-dry-sand", n=1.1, k_c=990.0, k_phi=1.5284e6, cohesion=0.0,
                wong_k0=4.0e7, wong_kuA=0.0,
                source="Chrono SCM drop tests (data/validation/README.md)")
SCM_WHEEL = Wheel(0.25, 0.20)
#: Where the models match: Bekker's pressure over the arc and an elastic-plastic memory.
MATCHING = ("bekker-arc", "wong")


def linear_soil_first_stop(scenario: Scenario, k_z: float) -> tuple[float, np.ndarray]:
    """Closed form of the first sinkage stage at ``n = 1/2``, where Eq. (24) is the linear
    spring ``F = k_z s`` and Eqs. (25-26) are linear: ``x(t) = expm(M t) [x0; 1]``, ``M`` the
    augmented matrix of Eq. (27). Returns the time the wheel first stops and the state
    ``(z_s, z_us, v_s, v_us)`` then."""
    rover, g = scenario.rover, scenario.gravity
    m_s, m_us, k_s, c_s = (rover.sprung_mass, rover.unsprung_mass, rover.suspension_stiffness,
                           rover.suspension_damping)
    matrix = np.array([[0, 0, 1, 0, 0], [0, 0, 0, 1, 0],
                       [-k_s / m_s, k_s / m_s, -c_s / m_s, c_s / m_s, g],
                       [k_s / m_us, -(k_s + k_z) / m_us, c_s / m_us, -c_s / m_us, g],
                       [0, 0, 0, 0, 0]])
    v0 = scenario.touch_speed
    start = np.array([0, 0, v0, v0, 1.0])

    def state(t):
        return expm(matrix * t) @ start

    step = 1e-4  # first sign change of the wheel's speed on a 0.1 ms grid, then Brent
    t = step
    while state(t)[3] > 0:
        t += step
    stop = brentq(lambda t: state(t)[3], t - step, t, xtol=1e-15)
    return stop, state(stop)[:4]


#: Per-fall quantities the engines are compared on: column -> (label, factor to its unit).
ENGINE_QUANTITIES = {"sinkage_max [m]": ("max sinkage [mm]", 1e3),
                     "force_max [N]": ("max force [N]", 1.0),
                     "work_soil [J]": ("soil work [J]", 1.0),
                     "liftoff_time [s]": ("lift-off time [s]", 1.0),
                     "touch_time [s]": ("touch time [s]", 1.0)}


def engines_agree(scenario: Scenario, log) -> pd.DataFrame:
    """The scenario through both engines: fall 1's values and the largest relative difference
    over all falls (touch times from fall 2, fall 1's being 0)."""
    fast = log.simulate(scenario, "validation, fast engine")
    reference = log.simulate(scenario, "validation, reference engine", engine="reference")
    rows = [{"quantity": "number of falls", "fast": len(fast.falls),
             "reference": len(reference.falls),
             "largest relative difference": float(len(fast.falls) != len(reference.falls))}]
    for column, (label, factor) in ENGINE_QUANTITIES.items():
        a, b = fast.falls[column].to_numpy(), reference.falls[column].to_numpy()
        count = min(len(a), len(b))
        first = 1 if column == "touch_time [s]" else 0
        relative = np.abs(a[first:count] - b[first:count]) / np.abs(b[first:count])
        rows.append({"quantity": label, "fast": a[0] * factor,
                     "reference": b[0] * factor,
                     "largest relative difference": float(np.nanmax(relative))})
    return pd.DataFrame(rows)


def closed_forms(scenario: Scenario, changing, log) -> pd.DataFrame:
    """Eq. (32)'s ratio on the paper case, and the linear soil's first stop in closed form."""
    n = scenario.soil.n
    ratio = changing.falls["work_exact_over_triangle [-]"].dropna().to_numpy()
    linear = replace(scenario, soil=replace(scenario.soil, n=0.5),
                     options=replace(scenario.options, soil_change="none"))
    result = log.simulate(linear, "validation, n = 1/2")
    first = result.falls.iloc[0]
    stop, state = linear_soil_first_stop(linear, first["k_z [N/m^(n+1/2)]"])
    dwell = result.timeseries[result.timeseries["stage"] == "dwell"].iloc[0]
    return pd.DataFrame([
        {"check": f"exact / triangle work = 2/(n + 3/2) at n = {n:g}",
         "closed form": 2 / (n + 1.5), "softfall": float(ratio[0]),
         "largest relative difference": float(np.max(np.abs(ratio * (n + 1.5) / 2 - 1)))},
        {"check": "n = 1/2: time of the wheel's first stop [s] (matrix exponential)",
         "closed form": stop, "softfall": first["dwell_start [s]"],
         "largest relative difference": abs(first["dwell_start [s]"] / stop - 1)},
        {"check": "n = 1/2: sinkage at the first stop [mm]", "closed form": state[1] * 1e3,
         "softfall": dwell["sinkage [m]"] * 1e3,
         "largest relative difference": abs(dwell["sinkage [m]"] / state[1] - 1)},
    ])


# --- Chrono SCM --------------------------------------------------------------------------------


def read_scm(run: str) -> pd.DataFrame:
    """The SCM run's table (columns as in ``data/validation/README.md``)."""
    name = SCM_RUNS[run][0]
    with resources.as_file(resources.files("softfall").joinpath(f"data/validation/{name}")) as p:
        return pd.read_csv(p, comment="#")


def scm_scenario(run: str, force_law: str, memory: str) -> tuple[Scenario, float]:
    """softfall's scenario for SCM run `run`, and the time [s] of its first touch on SCM's clock
    (SCM starts 1 mm above the surface at 2.42611 m/s)."""
    touch_speed = math.sqrt(SCM_START_SPEED ** 2 + 2 * SCM_GRAVITY * SCM_START_GAP)
    touch_time = (touch_speed - SCM_START_SPEED) / SCM_GRAVITY
    scenario = Scenario(rover=SCM_RUNS[run][1], wheel=SCM_WHEEL, soil=SCM_SOIL,
                        drop_height=touch_speed ** 2 / (2 * SCM_GRAVITY), gravity=SCM_GRAVITY,
                        options=Options(force_law=force_law, memory=memory),
                        run=Run(t_end=SCM_END - touch_time, max_falls=200, rtol=1e-9),
                        name=f"SCM {run}")
    return scenario, touch_time


def contact_summary(time, depth, in_contact) -> dict:
    """First-impact and global max depth, rest depth, first lift-off and next landing, and the
    number of contact episodes of a wheel-depth trace (depth [m] of the lowest point below the
    original surface, positive down)."""
    in_contact = np.asarray(in_contact, dtype=bool)
    starts = np.flatnonzero(in_contact & ~np.r_[False, in_contact[:-1]])
    ends = np.flatnonzero(~in_contact & np.r_[False, in_contact[:-1]])
    first_end = ends[0] if len(ends) else len(time)
    return {"first-impact max sinkage [mm]": 1e3 * float(np.max(depth[:first_end])),
            "global max sinkage [mm]": 1e3 * float(np.max(depth)),
            "rest depth [mm]": 1e3 * float(depth[-1]),
            "first lift-off [s]": float(time[ends[0]]) if len(ends) else float("nan"),
            "next landing [s]": float(time[starts[1]]) if len(starts) > 1 else float("nan"),
            "contact episodes": len(starts)}


def softfall_trace(result, touch_time):
    series = result.timeseries
    time = series["time [s]"].to_numpy() + touch_time
    contact = series["stage"].isin(["sinkage", "dwell", "elastic"]).to_numpy()
    return time, series["z_us [m]"].to_numpy(), contact


def scm_comparison(log, laws=("triangular", "triangular-exact", "bekker-arc"),
                   memories=("reset", "plastic", "wong")):
    """Both SCM runs beside softfall for every force law and memory: a table of the contact
    summary (SCM's row first), and the depth traces (SCM and the matching model) for a plot."""
    rows, traces = [], {}
    for run, (_, _, description) in SCM_RUNS.items():
        scm = read_scm(run)
        reference = contact_summary(scm["t"].to_numpy(), scm["sinkage"].to_numpy(),
                                    scm["Fz_scm"].to_numpy() > 0)
        rows.append({"run": run, "model": "Chrono SCM", **reference})
        traces[run] = {"description": description,
                       "Chrono SCM": (scm["t"].to_numpy(), scm["sinkage"].to_numpy())}
        for law in laws:
            for memory in memories:
                scenario, touch_time = scm_scenario(run, law, memory)
                result = log.simulate(scenario, f"validation, SCM {run} {law}/{memory}")
                time, depth, contact = softfall_trace(result, touch_time)
                summary = contact_summary(np.r_[time, SCM_END], np.r_[depth, depth[-1]],
                                          np.r_[contact, contact[-1]])
                rows.append({"run": run, "model": f"softfall {law} / {memory}", **summary})
                if (law, memory) in (MATCHING, ("triangular", "reset")):
                    traces[run][f"softfall {law} / {memory}"] = (time, depth)
    return pd.DataFrame(rows), traces


def scm_agreement(table: pd.DataFrame) -> pd.DataFrame:
    """Relative difference [%] of the matching model's summary from SCM's, per run."""
    rows = []
    for run, group in table.groupby("run", sort=False):
        scm = group[group["model"] == "Chrono SCM"].iloc[0]
        ours = group[group["model"] == f"softfall {MATCHING[0]} / {MATCHING[1]}"].iloc[0]
        for column in ("first-impact max sinkage [mm]", "global max sinkage [mm]",
                       "rest depth [mm]", "first lift-off [s]", "next landing [s]"):
            rows.append({"run": run, "quantity": column, "Chrono SCM": scm[column],
                         "softfall": ours[column],
                         "relative difference [%]": 100 * (ours[column] / scm[column] - 1)})
    return pd.DataFrame(rows)
