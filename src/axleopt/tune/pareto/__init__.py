"""The trade-off fronts of the worst band force ratio against a second quantity, by ε-constraint.

- :mod:`.front`: :func:`pareto_front` (the method, its verification and knee), :class:`ParetoFront`,
  :class:`FrontPoint`;
- :mod:`.quantities`: the :class:`FrontQuantity` protocol and :class:`RideQuantity` (N_MV);
- :mod:`.stability`: :class:`StabilityQuantity` (the linear critical speed);
- :mod:`.outputs`: the front as files (:func:`write_front`) and as a comparison-page section
  (:func:`front_section`).
"""

from .front import (
    KNEE_MIN_DISTANCE,
    MIN_POINTS,
    NEIGHBOUR_MAX_ITER,
    FrontPoint,
    ParetoFront,
    check_points,
    knee_index,
    pareto_front,
)
from .outputs import GENERATOR, front_section, write_front
from .quantities import FrontQuantity, RideQuantity
from .stability import StabilityQuantity

__all__ = [
    "GENERATOR",
    "KNEE_MIN_DISTANCE",
    "MIN_POINTS",
    "NEIGHBOUR_MAX_ITER",
    "FrontPoint",
    "FrontQuantity",
    "ParetoFront",
    "RideQuantity",
    "StabilityQuantity",
    "check_points",
    "front_section",
    "knee_index",
    "pareto_front",
    "write_front",
]
