"""Robot models: the perturbed unicycle (1)-(3) and its matched disturbances."""

from ringnav.plants.disturbances import (
    Disturbance,
    FunctionDisturbance,
    NoDisturbance,
    PiecewiseConstantRandom,
    Sinusoidal,
)
from ringnav.plants.unicycle import unicycle_rhs

__all__ = [
    "Disturbance",
    "FunctionDisturbance",
    "NoDisturbance",
    "PiecewiseConstantRandom",
    "Sinusoidal",
    "unicycle_rhs",
]
