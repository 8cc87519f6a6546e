"""Certificates: what a construction proved, what was measured, and how.

A :class:`Certificate` travels with every surface the product builds.  ``bound`` is the proven
upper bound of the deviation from the exact object (0 for exact constructions); ``measured`` is the
largest deviation found by an independent measurement over ``samples`` points; ``method`` says how
both were obtained.  :meth:`Certificate.require` turns a missed tolerance into an error, so a
result that does not meet its tolerance never passes silently.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from .errors import ToleranceUnreachableError

__all__ = ["Certificate"]


@dataclass(frozen=True)
class Certificate:
    """Proven bound and measured deviation of a constructed geometry from its exact definition."""

    tolerance: float
    bound: float
    measured: float
    samples: int
    method: str
    exact: bool = False

    def __post_init__(self) -> None:
        for name in ("tolerance", "bound", "measured"):
            value = getattr(self, name)
            if not isinstance(value, (int, float)) or math.isnan(value) or value < 0:
                raise ValueError(f"certificate {name} must be a non-negative number, got {value!r}")
        if not isinstance(self.samples, int) or self.samples < 0:
            raise ValueError(f"certificate samples must be a non-negative integer, got {self.samples!r}")
        if not self.method:
            raise ValueError("certificate method must say how the bound and the measurement were obtained")
        if self.exact and self.bound != 0.0:
            raise ValueError(f"an exact construction proves bound 0, got {self.bound!r}")

    @property
    def met(self) -> bool:
        """True when both the proven bound and the measurement are within the tolerance."""
        return self.bound <= self.tolerance and self.measured <= self.tolerance

    def require(self) -> "Certificate":
        """Return self, or raise :class:`ToleranceUnreachableError` when the tolerance is missed."""
        if not self.met:
            raise ToleranceUnreachableError(
                f"requested tolerance {self.tolerance:g} not met: proven bound {self.bound:.3g}, "
                f"measured {self.measured:.3g} over {self.samples} samples ({self.method})",
                limit=max(self.bound, self.measured))
        return self

    def to_dict(self) -> dict:
        return {"tolerance": self.tolerance, "bound": self.bound, "measured": self.measured,
                "samples": self.samples, "method": self.method, "exact": self.exact}
