"""Which engine runs a closed loop: the numpy engine of :mod:`ringnav.sim` or the kernel.

It sits above both engines (``sim`` and ``batch``), so that neither imports the
other's package: ``simulate(loop, config)`` is the one call that picks.
"""

from ringnav.dispatch.single import ENGINES, simulate

__all__ = ["ENGINES", "simulate"]
