"""Reference generators: the modified Van der Pol oscillator and the circle baseline, on a Ring."""

from ringnav.references.base import DIRECTIONS, Direction, Reference, ReferenceSignals
from ringnav.references.circle import Circle
from ringnav.references.governor import GovernedVanDerPol
from ringnav.references.ring import Ring
from ringnav.references.vdp import VanDerPol

__all__ = [
    "DIRECTIONS",
    "Circle",
    "Direction",
    "GovernedVanDerPol",
    "Reference",
    "ReferenceSignals",
    "Ring",
    "VanDerPol",
]
