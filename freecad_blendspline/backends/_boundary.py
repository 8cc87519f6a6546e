"""Boundary loops of a face, given as exact curves in the surface's parameter space (pcurves).

Written once for both backends: checks and orientation; the backends only turn each pcurve into
an edge on the surface (OCC builds the 3D curve from the pcurve, nothing is re-projected).

A loop is a sequence of 2-D :class:`NurbsCurve` s, each ending where the next starts; the first
loop is the outer boundary, the others are holes.  The material side follows OCC's convention:
outer loops run counter-clockwise in (u, v), holes clockwise; loops given the other way round
are reversed (the curves are not changed; the backend reverses the wire).
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from kernel.errors import BadInputError
from kernel.nurbs import NurbsCurve

__all__ = ["BoundaryLoop", "prepare_loops"]


class BoundaryLoop:
    """Checked pcurves of one loop and whether the backend must reverse the wire."""

    __slots__ = ("curves", "reverse", "signed_area")

    def __init__(self, curves: list[NurbsCurve], reverse: bool, signed_area: float):
        self.curves = curves
        self.reverse = reverse
        self.signed_area = signed_area


def _loop_polygon(curves: Sequence[NurbsCurve], samples: int = 64) -> np.ndarray:
    pts = []
    for c in curves:
        a, b = c.domain
        pts.append(c.evaluate(np.linspace(a, b, samples, endpoint=False)))
    return np.concatenate(pts)


def prepare_loops(boundary: Sequence[Sequence[NurbsCurve]], tolerance: float = 1e-9) -> list[BoundaryLoop]:
    """Check loops of pcurves (2-D, closed within ``tolerance`` in parameter space) and orient them."""
    if isinstance(boundary, NurbsCurve) or not boundary:
        raise BadInputError("boundary must be a list of loops, each a list of 2-D NURBS pcurves")
    loops = []
    for k, loop in enumerate(boundary):
        curves = [loop] if isinstance(loop, NurbsCurve) else list(loop)
        if not curves:
            raise BadInputError(f"boundary loop {k} is empty")
        for j, c in enumerate(curves):
            if not isinstance(c, NurbsCurve) or c.dim != 2:
                raise BadInputError(f"boundary loop {k}, curve {j}: a pcurve must be a 2-D NurbsCurve (u, v)")
        for j, c in enumerate(curves):
            nxt = curves[(j + 1) % len(curves)]
            end = c.evaluate(c.domain[1])
            start = nxt.evaluate(nxt.domain[0])
            gap = float(np.linalg.norm(end - start))
            if gap > tolerance:
                raise BadInputError(
                    f"boundary loop {k} is not closed: curve {j} ends at {end.tolist()} but curve "
                    f"{(j + 1) % len(curves)} starts at {start.tolist()} (gap {gap:.3g} in (u, v))")
        poly = _loop_polygon(curves)
        x, y = poly[:, 0], poly[:, 1]
        area = 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))
        if area == 0.0:
            raise BadInputError(f"boundary loop {k} encloses no area in (u, v)")
        want_positive = k == 0
        loops.append(BoundaryLoop(curves, reverse=(area > 0) != want_positive, signed_area=area))
    return loops
