"""Error kinds shared by the kernel, the backends and the job runner (JOBS.md "Exit codes").

Every error the product raises on purpose is a :class:`BlendSplineError` with a ``kind`` (the
report's ``error.kind``) and, where one exists, the ``limit`` (e.g. the largest feasible radius).
They derive from :class:`ValueError`, so callers that validate input can catch ``ValueError``.
"""

from __future__ import annotations

__all__ = [
    "BlendSplineError",
    "BadInputError",
    "RadiusTooLargeError",
    "NoContactError",
    "ToleranceUnreachableError",
    "UnsupportedError",
    "ERROR_KINDS",
]

ERROR_KINDS = ("bad_input", "radius_too_large", "no_contact", "tolerance_unreachable", "unsupported", "internal")


class BlendSplineError(ValueError):
    """Base of the documented errors: a message, a ``kind`` and an optional numeric ``limit``."""

    kind = "bad_input"

    def __init__(self, message: str, limit: float | None = None):
        super().__init__(message)
        self.limit = None if limit is None else float(limit)


class BadInputError(BlendSplineError):
    kind = "bad_input"


class RadiusTooLargeError(BlendSplineError):
    kind = "radius_too_large"


class NoContactError(BlendSplineError):
    kind = "no_contact"


class ToleranceUnreachableError(BlendSplineError):
    kind = "tolerance_unreachable"


class UnsupportedError(BlendSplineError):
    kind = "unsupported"
