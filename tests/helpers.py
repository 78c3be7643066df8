"""Shared test helpers."""

from dataclasses import replace
from pathlib import Path

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"


def modified(scenario, **sections):
    """`scenario` with fields of its sections replaced: modified(s, options={'memory': 'wong'})."""
    changes = {name: replace(getattr(scenario, name), **fields) if isinstance(fields, dict)
               else fields for name, fields in sections.items()}
    return replace(scenario, **changes)
