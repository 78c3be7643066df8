"""The fast engine's compiled core, in its parts: the data layout (:mod:`.layout`), DOP853's
tables and step (:mod:`.dop853_tables`, :mod:`.dop853`), the soil as the engine meets it
(:mod:`.contact`, on :mod:`softfall.equations`), the closed forms (:mod:`.closed_forms`),
events and their roots (:mod:`.events`), what a case records (:mod:`.records`), the stages
(:mod:`.stages`) and the driver (:mod:`.driver`). :mod:`softfall.fast` is its Python side.
"""

from .. import equations
from . import (
    cache,
    closed_forms,
    contact,
    dop853,
    dop853_tables,
    driver,
    events,
    layout,
    records,
    stages,
)

cache.flush_if_stale([equations, closed_forms, contact, dop853, dop853_tables, driver, events,
                      layout, records, stages])
