"""Quadrature wheel encoders: cumulative counts, quantized to the counts per revolution."""

from __future__ import annotations

import math
from dataclasses import dataclass

from ringnav.core.errors import ConfigError, require_positive


@dataclass(frozen=True, slots=True, kw_only=True)
class EncoderParams:
    """Wheel encoders read by the ESP32 and forwarded at a fixed rate.

    Parameters
    ----------
    counts_per_rev : int
        Counts per wheel revolution after gearing and x4 quadrature decoding
        (> 0). Default 1320: an 11-pulse Hall encoder on a 30:1 gear motor,
        a common choice for robots of the Qrobot's size (the paper does not say).
    rate : float
        Samples per second, Hz (> 0). Default 100.
    """

    counts_per_rev: int = 1320
    rate: float = 100.0

    def __post_init__(self) -> None:
        if isinstance(self.counts_per_rev, bool) or not isinstance(self.counts_per_rev, int):
            raise ConfigError("counts_per_rev", f"must be an integer, got {self.counts_per_rev!r}")
        if self.counts_per_rev <= 0:
            raise ConfigError("counts_per_rev", f"must be > 0, got {self.counts_per_rev!r}")
        require_positive("rate", self.rate)

    @property
    def radians_per_count(self) -> float:
        """Wheel angle of one count, rad."""
        return 2.0 * math.pi / self.counts_per_rev


def encoder_counts(angle: float, params: EncoderParams) -> int:
    """Cumulative count of a wheel at ``angle`` rad: ``floor(angle / (2 pi) * cpr)``.

    Quantization error is in ``[0, 1)`` count, i.e. at most
    ``2 pi / counts_per_rev`` rad of wheel angle.
    """
    return math.floor(angle * params.counts_per_rev / (2.0 * math.pi))
