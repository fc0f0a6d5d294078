"""ringnav: enter and circulate on a ring by tracking a modified Van der Pol reference.

The package follows the structure of the paper it implements:

- :mod:`ringnav.references` -- reference generators: the modified Van der Pol
  oscillator (14)-(16), (19), (21) and the time-parameterized circle baseline.
- :mod:`ringnav.plants` -- the perturbed unicycle (1)-(3) and its disturbances.
- :mod:`ringnav.controllers` -- body-frame errors (22), the robust law (26)-(27)
  and the Lyapunov function (31)-(32).
- :mod:`ringnav.sim` -- the sampled-data closed-loop engine and its
  :class:`~ringnav.sim.Trajectory` result.
- :mod:`ringnav.scenarios` -- scenarios as TOML data, parsed into frozen
  dataclasses.
- :mod:`ringnav.metrics`, :mod:`ringnav.viz`, :mod:`ringnav.cli`.
"""

import logging

from ringnav.core.errors import ConfigError

# The library logs (``logging.getLogger(__name__)``) but never configures logging:
# without a handler of the application's, nothing is printed (``ringnav -v`` adds one).
logging.getLogger(__name__).addHandler(logging.NullHandler())

__all__ = ["ConfigError", "__version__"]
__version__ = "0.1.0"
