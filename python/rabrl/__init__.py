"""rabrl: risk-averse Bayesian reward learning for navigation from demonstration.

Learn terrain costmaps for ground robots from a handful of driving demonstrations, with each
terrain class's uncertainty (docs/python.md). Cells are (col, row) with row 0 the top row;
world coordinates are metres with y up, as in the map files.
"""
from ._rabrl import (  # noqa: F401
    Demonstration,
    FeatureMap,
    MaxEntResult,
    Posterior,
    costmap,
    demonstration,
    demonstration_cells,
    expected_visits,
    learn,
    likelihood,
    map_from_labels,
    map_from_layers,
    plan,
    read_demonstrations,
    read_map,
    reproduce,
    risk_costmap,
    soft_values,
)

__version__ = "0.1.0"
__all__ = [
    "Demonstration", "FeatureMap", "MaxEntResult", "Posterior", "costmap", "demonstration",
    "demonstration_cells", "expected_visits", "learn", "likelihood", "map_from_labels",
    "map_from_layers", "plan", "read_demonstrations", "read_map", "reproduce", "risk_costmap",
    "soft_values",
]
