"""Robustness (issue 10): a bounded, seeded fuzz run of the job runner and property tests of the kernel.

The fuzz run (bench/fuzz_jobs.py: random, degenerate and malformed jobs of every kind) must produce no
crash: every case either passes within its own tolerance with a STEP written, or exits 2 with a
documented error kind and message; never exit 1, an exception, a hang, or a modified job file.  Its
one-line tally is printed at the end of the pytest run.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from bench.fuzz_jobs import fuzz, summary
from kernel.envelope import envelope_error
from kernel.errors import BlendSplineError
from kernel.quadrics import Cone, Cylinder, Plane, Sphere, Torus
from kernel.rolling_ball import rolling_ball_blend

FUZZ_CASES = 300


def test_fuzz_job_runner_never_crashes(record_property):
    tally = fuzz(seed=0, cases=FUZZ_CASES)
    record_property("summary", summary(tally))
    detail = "\n".join(f"{d}: {why}\n  {text[:300]}" for d, why, text in tally["crashes"])
    assert tally["crash"] == 0, f"{summary(tally)}\n{detail}"
    assert tally["passed"] > FUZZ_CASES // 5 and tally["clear"] > FUZZ_CASES // 5  # both kinds are exercised


_unit = st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(-1, 1)).filter(
    lambda v: math.hypot(*v) > 0.2)


@settings(max_examples=40, deadline=None)
@given(kind=st.sampled_from(["plane", "sphere", "cylinder", "cone", "torus"]), axis=_unit,
       shift=st.floats(-3, 3), size=st.floats(0.5, 5), radius=st.floats(0.01, 8),
       sides=st.tuples(st.sampled_from([-1, 1]), st.sampled_from([-1, 1])), scale=st.sampled_from([1e-3, 1.0, 1e3]))
def test_coaxial_blends_are_exact_or_a_clear_error(kind, axis, shift, size, radius, sides, scale):
    """Any coaxial pair (a sphere centred on the axis of the other surface) in any placement and scale:
    an exact blend whose envelope error is at rounding level, or a documented error; nothing else."""
    a = np.asarray(axis) / np.linalg.norm(axis)
    o = np.array([0.3, -0.2, 0.1]) * scale
    sphere = Sphere(o + shift * scale * a, size * scale)
    other = {"plane": lambda: Plane(o, a), "sphere": lambda: Sphere(o - 1.5 * scale * a, 2.0 * scale),
             "cylinder": lambda: Cylinder(o, a, 1.5 * scale), "cone": lambda: Cone(o, a, 0.6),
             "torus": lambda: Torus(o, a, 4.0 * scale, 1.0 * scale)}[kind]()
    box = (o - 30 * scale, o + 30 * scale)
    try:
        blend = rolling_ball_blend((sphere, other), radius * scale, sides, bounds=box, with_max_radius=False)
    except BlendSplineError as exc:
        assert str(exc) and exc.kind in ("bad_input", "radius_too_large", "no_contact", "unsupported")
        return
    assert blend.exact and blend.configuration == "revolution"
    for face in blend.faces:
        err, _ = envelope_error(face.surface, (sphere, other), radius * scale, sides, 24)
        assert err <= 1e-11 * scale * max(1.0, size, radius)
