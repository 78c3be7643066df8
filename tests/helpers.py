"""Shared test helpers."""

from dataclasses import replace
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def modified(scenario, **sections):
    """`scenario` with fields of its sections replaced: modified(s, options={'memory': 'wong'})."""
    changes = {name: replace(getattr(scenario, name), **fields) if isinstance(fields, dict)
               else fields for name, fields in sections.items()}
    return replace(scenario, **changes)


def free_flight(t, state, m_s, m_us, k_s, c_s, g):
    """The quarter rover off the soil, Eqs. (25-26) with F = 0 (z down): the rates of
    (z_s, z_us, v_s, v_us), for solve_ivp (``args=(m_s, m_us, k_s, c_s, g)``)."""
    spring = k_s * (state[0] - state[1]) + c_s * (state[2] - state[3])
    return [state[2], state[3], g - spring / m_s, g + spring / m_us]
