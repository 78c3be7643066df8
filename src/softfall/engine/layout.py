"""The fast engine's data: the row of a case's parameters, its per-fall record, its samples,
the codes it reports, the state record of a running case and the compile options.
"""

from numba import types

from ..rules import MAX_STEPS  # noqa: F401 (the most steps and pieces a case may take)

#: Row layout of a case's parameters (SI; options as codes).
PARAMETERS = (
    "sprung_mass", "unsprung_mass", "suspension_stiffness", "suspension_damping", "gravity",
    "radius", "width", "drop_height", "n", "k_c", "k_phi", "cohesion", "density",
    "diameter_exponent", "multipass_k1", "multipass_k2", "multipass_k3", "wong_k0", "wong_kuA",
    "slip", "t_end", "rtol", "max_falls", "force_law", "memory", "soil_change",
    "reece_gravity_scaling", "wide_contact_error",
)
P = {name: index for index, name in enumerate(PARAMETERS)}
LAWS = ("triangular", "triangular-exact", "bekker-arc")
MEMORIES = ("reset", "plastic", "wong")
SOIL_CHANGES = ("none", "density-law", "reece")

#: Per-fall record layout, the keys the reference engine records.
FALL_FIELDS = (
    "fall", "touch_time", "wheel_speed_touch", "body_speed_touch", "sinkage_touch",
    "sinkage_max", "sinkage_max_time", "force_max", "work_soil_start", "impact_loss",
    "dwell_start", "dwell_end", "liftoff_time", "flight_apex", "flight_apex_time", "rut_depth",
    "k_z", "unit_weight", "cohesion", "density", "k_c", "k_phi",
)
(F_FALL, F_TOUCH_TIME, F_WHEEL_SPEED, F_BODY_SPEED, F_SINKAGE_TOUCH, F_SINKAGE_MAX,
 F_SINKAGE_MAX_TIME, F_FORCE_MAX, F_WORK_SOIL_START, F_IMPACT_LOSS, F_DWELL_START, F_DWELL_END,
 F_LIFTOFF_TIME, F_APEX, F_APEX_TIME, F_RUT_DEPTH, F_K_Z) = range(17)

#: Columns of the recorded samples.
SAMPLE_FIELDS = ("time", "z_s", "z_us", "v_s", "v_us", "soil_force", "sinkage", "stage",
                 "fall", "soil_work", "damper_work", "impact")

#: What a run of a case gives beside its falls and samples, a row of floats each.
SUMMARY_FIELDS = ("falls", "termination", "error", "flags", "energy_residual",
                  "samples_recorded", "samples_needed", "work_soil", "work_damper")
(O_FALLS, O_TERMINATION, O_ERROR, O_FLAGS, O_RESIDUAL, O_SAMPLES, O_NEEDED, O_WORK_SOIL,
 O_WORK_DAMPER) = range(9)

TERMINATIONS = ("t_end", "max_falls", "rest")
T_END, MAX_FALLS, REST = 0, 1, 2  # codes of TERMINATIONS
#: Error codes of a case (0: none). "step_budget": the run took more than MAX_STEPS steps and
#: pieces; "bad_arrays": the arrays it was given cannot hold its falls.
ERRORS = ("none", "sinkage_beyond_radius", "contact_past_45_degrees", "step_budget",
          "bad_arrays")
BEYOND_RADIUS, WIDE_CONTACT_ERROR, STEP_BUDGET, BAD_ARRAYS = 1, 2, 3, 4  # codes of ERRORS
#: Warning flags (bits). CUT_SINKING: the run ended at t_end with the wheel still going down.
WIDE_CONTACT, EXTRAPOLATED, LINE_RAISED, CUT_SINKING = 1, 2, 4, 8
#: Stages (the codes of softfall.results.STAGES); DONE: the run has ended.
SINKAGE, DWELL, PULL_OUT, ELASTIC, DONE = 1, 2, 3, 4, 5

#: The state of a running case, one float64 record (indices below): where it is (time, stage,
#: fall), the soil of its fall, the surface and Wong's line with its rest margin, what it has
#: recorded and its energy audit. With the state vector y (z_s, z_us, v_s, v_us, soil work,
#: damper work) and a workspace it is all a stage function needs to carry the case on.
(S_TIME, S_STAGE, S_COUNT, S_SURFACE, S_DEEPEST, S_IMPACT, S_TERMINATION, S_ERROR, S_FLAGS,
 S_SAMPLES, S_NEEDED, S_STEPS, S_H_LAST, S_ASCENDING,
 S_DENSITY, S_UNIT_WEIGHT, S_COHESION, S_K_C, S_K_PHI, S_PRESSURE_COEFFICIENT, S_K_Z,
 S_LINE_DEPTH, S_LINE_FORCE, S_LINE_SLOPE, S_REST) = range(25)
S_AUDIT_DEVIATION, S_AUDIT_LARGEST, S_MAX_STEP, S_E0 = range(27, 31)
STATE_SIZE = 31  # S_REST: 3 values (Wong's line's slope, its rest depth, the margin's threshold)
#: Rows of a case's workspace (6 columns each): the DOP853 stages (with the dense output's), its
#: dense output's 7 rows, scratch states, the event values at a closed-form piece's ends, the
#: absolute tolerances of the state vector, (in column 0 of its 8 rows) the Bernstein
#: coefficients of the wheel's speed on a part of a step (softfall.engine.events.first_turn),
#: and, on Wong's line, the linear forms of the wheel's speed's second to fourth derivatives
#: (softfall.engine.events.line_forms).
W_STAGES, W_RCONT, W_Y, W_NEW, W_TRIAL, W_PROBE, W_START, W_GA, W_GB, W_ATOL, W_SCAN, \
    W_FORMS = 0, 16, 23, 24, 25, 26, 27, 28, 29, 30, 31, 39
WORK_ROWS = 42

#: Compiled once, cached on disk. "contract" lets a * b + c be one fused multiply-add (one
#: rounding instead of two, where the CPU has it): each stage of a step waits on the last, and
#: this shortens the wait (~9% a case).
COMPILED = dict(cache=True, nogil=True, error_model="numpy", fastmath={"contract"})
#: The engine runs without numba's reference counting, its entry point included: it allocates
#: nothing (a case's arrays and workspace come from its caller, softfall.fast), and every
#: array passed to a function otherwise costs an atomic reference count at each call, a third
#: of a run's time. Each function is compiled once and called; LLVM inlines the small ones
#: where they are used.
CALLED = dict(COMPILED, _nrt=False)
#: The hot path is inlined by numba itself (a step's right-hand side with its force law, the
#: dense output, the events and samples of each step): as calls, each would pass its arrays
#: field by field (a case ~7% slower). Inlining more costs compile time for nothing: numba
#: types every inlined copy anew (the closed forms, events and stage helpers inlined too made
#: the compile ~6 s longer). Where a function is called once, inlining it saves compile time
#: instead: the driver's loop, inlined into its entry point, is linked and optimised once.
INLINED = dict(COMPILED, inline="always")
#: The array types of the engine (C-contiguous vectors and tables of float64), for the
#: argument types its compile plan gives (softfall.engine.cache.parts).
VECTOR, TABLE = types.float64[::1], types.float64[:, ::1]

#: Steps are bounded by this fraction of the shortest natural period (as in the reference engine).
STEP_FRACTION = 1.0 / 20.0
LOAD_TOLERANCE = 1e-9  # as the reference engine's
#: A recorded series has this many samples per twentieth of the closed-form oscillator's
#: period (flight, dwell), so that it plots smoothly; the engine itself needs only the pieces'
#: ends.
SERIES_DETAIL = 4
