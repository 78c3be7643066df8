"""The fast engine: the same model as :mod:`.simulate`, compiled with numba.

What differs from the reference engine is only how the equations are solved:

* flight and dwell are linear, so they are solved in closed form (the centre of mass falls
  freely while the suspension's relative motion is a damped oscillator; in dwell the sprung mass
  alone is one), and the damper's work is the oscillator's loss of energy, exactly;
* sinkage and Wong's elastic stage are integrated by Dormand and Prince's 8(5,3) pair with its
  7th-order dense output (Hairer, Norsett & Wanner, *Solving ODEs I*, II.10), the method of the
  reference engine, with the same error control; the first step after a touch-down is sized
  for the force's s^(n+1/2) onset, which is not smooth, instead of being found by rejections;
* every stage boundary is a root of its event function, found by Newton's method kept inside
  the sign change's bracket where the slope is known (the closed forms; the dense output's
  velocity and depth, from its polynomial), else by the Illinois method; steps are bounded by a
  twentieth of the shortest natural period (on Wong's line, of the line's own), as in the
  reference engine, so that a short hop is not stepped over; while sinking, the wheel's speed is
  also checked at its least value inside a step, as a shallow dip through zero can be shorter
  than any bound;
* closed-form stages are searched in pieces that can hold at most one crossing of each
  boundary: in dwell, from turn to turn of the load (the load's rate solves the sprung mass's
  oscillator equation, so its zeros are in closed form, half a damped period apart); in
  flight, pieces in which the wheel's velocity is monotone or turns back at most once without
  reaching zero, so that it has at most one zero: from turn to turn of its acceleration (the
  zeros of its jerk, a derivative of the suspension's oscillator, in closed form), cut at the
  acceleration's zero between them where the velocity might cross zero twice.

The compiled engine's one entry point, :func:`simulate_rows`, runs rows of parameters
(:data:`PARAMETERS`; one case is one row) without the GIL, for threads to share out. The compiled
core is the package :mod:`softfall.engine`, in its parts; this module is its Python side:
a scenario as a row, the checks before a run, its errors, and the result of one run.
"""

import math
import sys
import threading
import time
from pathlib import Path

import numpy as np

from .engine.contact import shortest_periods
from .engine.driver import simulate_rows
from .engine.layout import (  # noqa: F401 (the engine's layout, used through this module)
    BAD_ARRAYS,
    BEYOND_RADIUS,
    CUT_SINKING,
    ERRORS,
    FALL_FIELDS,
    LAWS,
    LINE_RAISED,
    MAX_STEPS,
    MEMORIES,
    O_ERROR,
    O_FALLS,
    O_FLAGS,
    O_NEEDED,
    O_SAMPLES,
    O_TERMINATION,
    PARAMETERS,
    SAMPLE_FIELDS,
    SINKAGE,
    SOIL_CHANGES,
    STATE_SIZE,
    STEP_BUDGET,
    SUMMARY_FIELDS,
    TERMINATIONS,
    WIDE_CONTACT_ERROR,
    WORK_ROWS,
    P,
)
from .errors import CutShortWarning, SoftfallInputError, UnloadingLineWarning
from .results import build_result, cut_short_message, unloading_line_message
from .rules import MAX_PERIODS, check_damper_steps, check_run_length, damper_too_strong
from .scenario import load_scenario, numeric_values
from .wheel_force import ARC_QUADRATURE_NODES, beyond_radius, contact_half_angle, jacobi_rule


def engine_is_compiled() -> bool:
    """Whether the compiled engine is on disk already (else :func:`load_engine` compiles it);
    with numba's compiler switched off (``NUMBA_DISABLE_JIT=1``, for debugging), there is
    nothing to compile."""
    from numba import config

    from .engine.cache import is_cached

    return bool(config.DISABLE_JIT) or is_cached(simulate_rows)


#: What a first run says while it compiles the engine.
COMPILING = "compiling the fast engine (once after installing: 20-50 s) ..."


def _to_stderr(line: str) -> None:
    print(f"softfall: {line}", file=sys.stderr, flush=True)


_LOADING, _LOADED = threading.Lock(), threading.Event()


def load_engine(announce=_to_stderr) -> None:
    """Load the compiled engine from the disk cache, once a process (threads wait for the
    first), by running a few microseconds of the bundled paper scenario. The first time after
    installing, it compiles it (:func:`softfall.engine.cache.compile_stages`: its stages in two
    processes at once, then the driver; 20-50 s) and says so by `announce` (a line to
    stderr; None: nothing)."""
    if _LOADED.is_set():
        return
    with _LOADING:
        if not _LOADED.is_set():
            _load_engine(announce)
            _LOADED.set()


def _load_engine(announce) -> None:
    from .engine.cache import compile_stages

    compiling = not engine_is_compiled()
    if compiling:
        if announce:
            announce(COMPILING)
        start = time.perf_counter()
        compile_stages()
    arrays = case_arrays(load_scenario(Path(__file__).parent / "data" / "scenarios" /
                                       "paper.toml"))
    arrays[0][0, P["t_end"]] = 1e-6
    simulate_rows(*arrays)
    if compiling and announce:  # (the driver's entry point was compiled by this run)
        announce(f"compiled in {time.perf_counter() - start:.0f} s")


def case_arrays(scenario, samples: int = 0) -> tuple[np.ndarray, ...]:
    """The arguments of :func:`simulate_rows` for one scenario: its parameter row, its
    quadrature, a per-fall table (of NaN), a summary, a table of `samples` samples and a
    workspace."""
    nodes, weights = quadrature(scenario.soil.n, scenario.options.force_law)
    return (parameters_of(scenario)[None, :], nodes[None, :], weights[None, :],
            np.full((1, scenario.run.max_falls, len(FALL_FIELDS)), np.nan),
            np.empty((1, len(SUMMARY_FIELDS))), np.empty((1, samples, len(SAMPLE_FIELDS))),
            *workspace())


def workspace() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A running case's state record, state vector and workspace, for :func:`simulate_rows`
    (one set a thread; each case of a call starts them anew)."""
    return np.empty(STATE_SIZE), np.empty(6), np.empty((WORK_ROWS, 6))


def quadrature(n: float, law: str):
    """Gauss-Jacobi nodes and weights for the arc law (zeros of length 1 for the others)."""
    if law != "bekker-arc":
        return np.zeros(ARC_QUADRATURE_NODES), np.zeros(ARC_QUADRATURE_NODES)
    return jacobi_rule(float(n), ARC_QUADRATURE_NODES)


def parameters_of(scenario) -> np.ndarray:
    """A scenario as one row of :data:`PARAMETERS`."""
    options = scenario.options
    values = numeric_values(scenario)  # (None, a soil field not given, becomes NaN)
    values.update(
        force_law=LAWS.index(options.force_law), memory=MEMORIES.index(options.memory),
        soil_change=SOIL_CHANGES.index(options.soil_change),
        reece_gravity_scaling=float(options.reece_gravity_scaling),
        wide_contact_error=float(options.wide_contact == "error"),
    )
    return np.array([values[name] for name in PARAMETERS], dtype=float)


def check_run_lengths(rows: np.ndarray, where) -> None:
    """Refuse, before any run starts, a row whose ``t_end`` spans more than
    :data:`softfall.rules.MAX_PERIODS` of its shortest natural period, or whose damper would
    need too many steps (:func:`softfall.rules.check_damper_steps`); `where(i)` names row i."""
    periods = np.empty(len(rows))
    shortest_periods(rows, periods)
    t_end, m_s, m_us, damping = (rows[:, P[name]] for name in (
        "t_end", "sprung_mass", "unsprung_mass", "suspension_damping"))
    with np.errstate(invalid="ignore", over="ignore"):  # (a period NaN, a product past 1e308)
        too_long = ~(t_end <= MAX_PERIODS * periods)
        too_strong = damper_too_strong(t_end, m_s, m_us, damping)
    if too_long.any():
        index = int(np.argmax(too_long))
        check_run_length(where(index), float(t_end[index]), float(periods[index]))
    if too_strong.any():
        index = int(np.argmax(too_strong))
        check_damper_steps(where(index), float(t_end[index]), float(m_s[index]),
                           float(m_us[index]), float(damping[index]))


def _flag_warnings(flags: int, scenario, count: int) -> list:
    """``(message, category)`` of the warnings a run's flags tell that its per-fall table does
    not (the others come from the table: :func:`softfall.results.fall_warnings`); `count`: its
    falls."""
    found = []
    if flags & LINE_RAISED:
        found.append((unloading_line_message(scenario.soil.name), UnloadingLineWarning))
    if flags & CUT_SINKING:
        found.append((cut_short_message(count, scenario.run.t_end), CutShortWarning))
    return found


def raise_for(error: int, scenario, falls) -> None:
    """Raise the clear error a run's error code stands for (`falls`: its per-fall records, the
    last the fall it stopped in), worded as the reference engine words it."""
    if error == BEYOND_RADIUS:
        raise beyond_radius(scenario.wheel.radius, scenario.wheel.radius)
    if error == WIDE_CONTACT_ERROR:
        fall, depth = int(falls[-1, 0]), float(falls[-1, FALL_FIELDS.index("sinkage_max")])
        angle = math.degrees(float(contact_half_angle(depth, scenario.wheel.radius)))
        raise SoftfallInputError(
            f"fall {fall}: contact half-angle {angle:.1f} deg passes 45 deg, where the "
            f"{scenario.options.force_law!r} law stops holding, and model.wide_contact = "
            "'error'; 'bekker-arc' holds to the wheel's radius")
    if error == STEP_BUDGET:
        raise SoftfallInputError(
            f"the run took more than {MAX_STEPS:.3g} integration steps before t_end = "
            f"{scenario.run.t_end:g} s (a stiff Wong line or soil): lower t_end or max_falls")
    if error == BAD_ARRAYS:
        raise SoftfallInputError(f"run.max_falls = {scenario.run.max_falls}: the engine was "
                                 "given no room for the falls")


def simulate_fast(scenario, samples: int = 4096):
    """The fast engine behind :func:`softfall.simulate` (``engine="fast"``)."""
    rows, nodes, weights, falls, summary, buffer, *space = case_arrays(scenario, samples)
    check_run_lengths(rows, lambda _: "run")
    load_engine()
    while True:
        simulate_rows(rows, nodes, weights, falls, summary, buffer, *space)
        count, termination, error, flags, recorded, needed = (
            int(summary[0, field]) for field in (O_FALLS, O_TERMINATION, O_ERROR, O_FLAGS,
                                                 O_SAMPLES, O_NEEDED))
        if needed <= samples or error:
            break
        samples = needed + 16
        buffer = np.empty((1, samples, len(SAMPLE_FIELDS)))
    falls, buffer = falls[0], buffer[0]
    raise_for(error, scenario, falls[:max(count, 1)])
    first = np.zeros((1, len(SAMPLE_FIELDS)))  # the state at first contact
    first[0, 3:5] = scenario.touch_speed
    first[0, 7:9] = SINKAGE, 1
    data = np.vstack([first, buffer[:recorded]])
    return build_result(scenario, dict(zip(SAMPLE_FIELDS, data.T, strict=True)),
                        dict(zip(FALL_FIELDS, falls[:count].T, strict=True)),
                        TERMINATIONS[termination], _flag_warnings(flags, scenario, count), "fast")
