"""kernel.certify.Certificate: validation, and a missed tolerance is an error with the limit."""

import math

import pytest

from kernel.certify import Certificate
from kernel.errors import ToleranceUnreachableError


def test_met_and_require():
    ok = Certificate(tolerance=1e-6, bound=5e-7, measured=1e-8, samples=100, method="m")
    assert ok.met and ok.require() is ok
    for bound, measured in ((2e-6, 1e-8), (1e-7, 3e-6)):
        bad = Certificate(tolerance=1e-6, bound=bound, measured=measured, samples=100, method="m")
        assert not bad.met
        with pytest.raises(ToleranceUnreachableError, match="not met") as info:
            bad.require()
        assert info.value.kind == "tolerance_unreachable"
        assert info.value.limit == pytest.approx(max(bound, measured))


@pytest.mark.parametrize("field, value, words", [
    ("bound", -1.0, "bound"), ("measured", math.nan, "measured"), ("tolerance", "1e-6", "tolerance"),
    ("samples", -3, "samples"), ("method", "", "method"),
])
def test_bad_certificates(field, value, words):
    args = dict(tolerance=1e-6, bound=0.0, measured=0.0, samples=1, method="m")
    args[field] = value
    with pytest.raises(ValueError, match=words):
        Certificate(**args)


def test_exact_means_bound_zero():
    with pytest.raises(ValueError, match="exact"):
        Certificate(tolerance=1e-6, bound=1e-9, measured=0.0, samples=1, method="m", exact=True)
    assert Certificate(tolerance=1e-6, bound=0.0, measured=1e-15, samples=1, method="m", exact=True).to_dict()["exact"]
