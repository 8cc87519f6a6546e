"""Corner (vertex) blends where the edge blends at a vertex of three (or more) quadric faces meet.

Edge k (k = 0, 1, 2) is the rolling-ball blend of radius ``radii[k]`` between faces k and k + 1
(mod 3): ``radii = (r01, r12, r20)`` as in JOBS.md ``corner``; face k + 2 is the edge's *third*
face, the one the vertex lies on.  Ball sides as in :func:`kernel.rolling_ball.rolling_ball_blend`:
a ball centre is at signed distance ``ball_side[k] * r`` from face k.

**N-sided corners** (issue item 2: pyramid and hexagonal apices): N > 3 faces in order around the
vertex, edge k between faces k and k + 1 (mod N), work the same way wherever one ball touches all N
faces (a regular apex; otherwise UnsupportedError): the corner is the spherical N-gon of that ball,
a fan of N exact triangles about the ball's point in the mean contact direction, each collapsed
there.  All fan triangles lie on one sphere, so the even-valence twist condition (bspline_digest 10,
parity) never arises.  The torus corner is for three faces only.

Three constructions, chosen by the radii (canal_digest.md B and F.5; anchors.md 1.2.3 for OCC):

* **sphere** (all radii equal, any quadric faces).  The three spines meet in the point c at
  signed distance ``ball_side[k] * r`` from all three faces (exact linear solve for planes, Newton
  on the three signed distances otherwise).  The ball there touches the faces at t0, t1, t2; each
  edge blend ends at its characteristic arc, the great-circle arc t_k -> t_(k+1) (a constant-radius
  blend's sections are great circles), so the corner is the spherical triangle (t0, t1, t2).  It is
  one exact rational biquadratic patch with a collapsed edge at t2: for a unit great-circle arc
  from A to B the rational quadratic with homogeneous control points ``(A, 1), ((A + B)/2, k),
  (k B, k)``, ``k = (1 + A.B)/2``, is exact (the invariant ``w1^2/(w0 w2) = k = cos^2(half angle)``
  of the symmetric form ``(1, cos h, 1)``, P1 = (A + B)/(1 + A.B)).  These points are linear in
  the homogeneous A, so applying them to the poles of the rational arc A(u) = t0 -> t1 gives the
  exact triangle as a tensor patch, degree (2, 2) (one more u-span per 120 degrees of t0 t1).
  The edge blends are cut at c's spine parameter: exact cylinders and tori by their analytic
  range, exact pipes along conic spines (perpendicular equal cylinders: the 6-way pipe cross) by
  inserting the spine parameter of c to full multiplicity and keeping one side.
* **torus** (two equal radii r on the edges a, b sharing face F, the third r3 > r, planar faces
  with F perpendicular to the other two; digest F.5, OCC's ``ChFiKPart_ComputeData::ComputeCorner``).
  The ball of radius r rolls between F and the big edge blend cylinder C (axis perpendicular to F):
  the exact torus of minor radius r and major radius r3 - r about C's axis, in the plane of the
  r-ball centres; its spine arc runs from the ball touching F and G (on the spine of edge a,
  tangent to it because G is perpendicular to F) to the ball touching F and H (edge b).  Edges a, b
  are cut at those balls, C at the torus' plane.  Krasauskas's corner before the shift (radii
  3/2, 1, 1) is this torus: minor 1, major 1/2, centred at the origin with axis z (digest C).
* **spherical** (otherwise): Dahl's *spherical corner* (digest B) in the variant
  where every transition ends on a great circle.  A vertex ball of radius R (default the median
  radius) touches all three faces; the corner is the spherical triangle of that ball as above.  An
  edge with r != R ends at setback distance ``s`` (``setback``) from the plane through the vertex
  ball's centre normal to the edge, and a *transitional* canal surface (variable radius) joins it
  to the vertex ball: spine the cubic Bezier ``P0 = Q + s e, P1 = Q + s e/2, P2 = c + s e/2,
  P3 = c`` in the bisector plane of its two faces (c the vertex ball centre, Q = c + (r - R) w the
  point of the r-spine level with c, e the edge direction away from the vertex, w the in-bisector
  direction along which the distance to both faces grows at unit rate), radius law ``r(t)`` = the
  distance to the faces, Bernstein poles (r, r, R, R).  So ``r' = 0`` and ``m'`` is along e at both
  ends: the characteristic circles there are the great circles normal to e, the edge blend's end
  arc at t = 0 and the triangle's side at t = 1.  Two canal surfaces tangent to one sphere along one
  circle are tangent there, and an envelope of spheres touching a plane touches it along the
  contact curve, so the corner is G1 *exactly*, the gaps are rounding, and every face is exact:
  the transition is the rational arc from the constant Gauss images u_i to u_j on the circle
  ``N.m' = -r'``: pole of the chord ``P1 = (b (A x B) + (B - A) x a)/(a.(A x B))`` (a = m',
  b = -r', A = u_i, B = u_j: solve ``P.a = b, P.A = 1, P.B = 1``), weights ``(Y, X, X)`` with
  ``X/Y = cos^2(half angle) = (|a|^2 - b^2) delta^2/(|a|^2 |n|^2 - b^2 delta^2)`` (n, delta the
  numerator and denominator of P1); X and Y share the factor ``|a|^2 - b^2``, which cancels
  (:func:`transition_surface`), and times r and shifted by m the patch has bidegree (7, 2), 8 x 3
  poles (:func:`kernel.canal.canal_arc_surface`, which does not use the constant Gauss images,
  gives the same surface at degree 21).

  Why this method and not a Coons/Gregory or Hermite filler from boundary and cross-boundary data:
  those meet the rational boundary arcs only to a fitting tolerance and need solved twist
  compatibilities (and OCC's own fallback, ``GeomFill_ConstrainedFilling``, degree 11), while this
  one is exact: measured gaps ~1e-15, tangent-plane jumps ~1e-5 degree (the normal at the collapsed
  pole of the triangle is taken 1e-7 inside), 9 poles for the corner patch itself (OCC: a 3 x 9
  rolling-ball patch, edge tolerance 9e-7) plus 24 per transition (two of them when R is the
  median radius), and no folds (checked).  Krasauskas's PN patch (bidegree (3, 4)) is a single
  patch but needs the Clifford-algebra data of digest C per corner; Dahl's sequential corner needs a
  quartic spine between offset cylinders; the variant of Dahl's spherical corner whose transitions
  end along the axis of the vertex balls closes with a spherical cap on one small circle, which
  puts a zero-angle cusp into every face at its contact point, hence the great-circle ends here.

  On **curved faces** the contact normals vary and the transition is not rational in closed form;
  it is the same canal surface, fitted (:func:`curved_transition`): the spine is a cubic Hermite
  curve from the r-spine point at arc length ``setback`` beyond the corner (tangent to it) to c
  (tangent e = u_i x u_j), pushed onto the set of balls touching both faces; the radius is the
  distance to the faces (so r' = 0 at both ends again); at samples the sections are the exact
  rational arcs between the two contacts on the characteristic circle, and their homogeneous
  control points are interpolated in t by quintic splines until they deviate at most tolerance/10
  from the exact sections at the midpoints (measured, not proven: the certificate is not exact).
  Gaps are ~1e-10 and jumps ~1e-5 degree, but a transition has 33 to 65 x 3 poles.  Without a given
  setback, a transition that folds (balls larger than its spine's bend) or cuts another face is
  retried 2 and 4 times longer.

**Edge lengths** (``edge_lengths``; the faces themselves are unbounded): the corner uses, along edge
k, the arc length from the vertex (the common point of the faces) to the farthest foot on the edge
of its points on faces k and k + 1: the ends of the edge blends' cut arcs (where each stops being part
of the corner; at the setback for a transition) and the contacts of the corner faces
(:func:`corner_edge_needs`).  A sphere corner of perpendicular planes needs r along each edge, a box
corner (1, 2, 3) needs (5, 3, 5): R + setback on the edges with r != R, and on the x edge the width 3
of the r = 3 blend on the face z = 0.  An edge shorter than that is RadiusTooLargeError with the
largest t such that t * radii fit (closed form on planes, where the corner is similar in t about the
vertex; a secant search otherwise).

Measurement (:func:`measure_corner`, independent of the constructions): along every shared boundary
(:class:`Boundary`) points of one side are projected on the other (a NURBS face: Gauss-Newton
from the nearest of a grid; a quadric: its analytic distance) and the normals compared
(orientation-free angle).  ``gap_max`` and ``g1_max_deg`` are the maxima; ``fold_min`` is the
smallest ``n . n_ref`` over a dense grid of each corner face (n_ref its normal at the domain centre),
which must stay positive (no fold).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np

from . import bezier
from .certify import Certificate
from .envelope import surface_points_normals
from .errors import BadInputError, NoContactError, RadiusTooLargeError, UnsupportedError
from .nurbs import NurbsSurface
from .quadrics import Cylinder, Frame, Plane, Quadric, Torus, circle_arc_nurbs

__all__ = ["CornerFace", "Boundary", "CornerBlend", "corner_blend", "corner_point", "sphere_triangle",
           "transition_surface", "boundary_samples", "measure_corner", "fold_measure", "corner_edge_needs",
           "DEFAULT_TOLERANCE"]

DEFAULT_TOLERANCE = 1e-6
G1_GOAL_DEG = 0.01   # issue 6: tangent-plane jump along every boundary, degrees


# --------------------------------------------------------------------------- value types


@dataclass(frozen=True)
class CornerFace:
    """One face of the corner: ``role`` "edge" (a trimmed edge blend, ``edge`` its index) or
    "corner"; ``kind`` "cylinder", "torus", "pipe", "sphere" or "transition"; ``analytic`` the exact quadric
    it is a patch of (with ``analytic_range`` in that quadric's OCC parameters) or None."""

    surface: NurbsSurface
    kind: str
    role: str
    exact: bool
    edge: int | None = None
    analytic: Quadric | None = None
    analytic_range: tuple[tuple[float, float], tuple[float, float]] | None = None

    def __post_init__(self) -> None:
        if self.role not in ("edge", "corner"):
            raise ValueError(f"role must be 'edge' or 'corner', got {self.role!r}")


@dataclass(frozen=True)
class Boundary:
    """A shared boundary: side ``side`` ("u0", "u1", "v0", "v1") of face ``face`` (index into
    :attr:`CornerBlend.faces`) lies on ``target``: ("face", j) or ("quadric", k)."""

    face: int
    side: str
    target: tuple[str, int]

    def __post_init__(self) -> None:
        if self.side not in ("u0", "u1", "v0", "v1"):
            raise ValueError(f"side must be one of u0, u1, v0, v1, got {self.side!r}")
        if self.target[0] not in ("face", "quadric"):
            raise ValueError(f"target must be ('face', j) or ('quadric', k), got {self.target!r}")


@dataclass(frozen=True)
class CornerBlend:
    """The corner: trimmed edge blends, corner faces, their shared boundaries and the measures."""

    edge_faces: tuple[CornerFace, ...]
    corner_faces: tuple[CornerFace, ...]
    boundaries: tuple[Boundary, ...]
    quadrics: tuple[Quadric, ...]
    certificate: Certificate
    g1_max_deg: float
    gap_max: float
    fold_min: float
    method: str
    vertex_ball: tuple[np.ndarray, float]

    @property
    def faces(self) -> tuple[CornerFace, ...]:
        return self.edge_faces + self.corner_faces

    @property
    def corner_poles(self) -> int:
        return int(sum(f.surface.shape[0] * f.surface.shape[1] for f in self.corner_faces))


# --------------------------------------------------------------------------- input checks


def _finite_number(value: Any, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise BadInputError(f"{name} must be a number, got {value!r}")
    x = float(value)
    if not math.isfinite(x):
        raise BadInputError(f"{name} must be finite, got {value!r}")
    return x


def _check(quadrics: Any, radii: Any, ball_side: Any, setback: Any, near: Any, tolerance: Any) -> tuple:
    try:
        qs = tuple(quadrics)
    except TypeError:
        raise BadInputError("a corner needs three (or more) surfaces") from None
    if len(qs) < 3:
        raise BadInputError(f"a corner needs three or more surfaces (exactly three for a 3-edge vertex), got {len(qs)}")
    n = len(qs)
    for q in qs:
        if not isinstance(q, Quadric):
            raise UnsupportedError(f"corner blends are made between natural quadrics, got {type(q).__name__}")
    if len(set(qs)) != n:
        raise BadInputError("two of the surfaces are the same surface: they do not make a vertex")
    what = "(r01, r12, r20)" if n == 3 else "(one per edge k between surfaces k and k + 1)"
    try:
        rs = tuple(radii)
    except TypeError:
        raise BadInputError(f"radii must be {n} positive numbers {what}, got {radii!r}") from None
    if len(rs) != n:
        raise BadInputError(f"radii must be {n} positive numbers {what} for {n} surfaces, got {radii!r}")
    rs = tuple(_finite_number(r, f"radii[{k}]") for k, r in enumerate(rs))
    if any(r <= 0 for r in rs):
        raise BadInputError(f"radii must be positive, got {list(rs)}")
    try:
        sides = tuple(ball_side)
    except TypeError:
        raise BadInputError(f"ball_side must be {n} numbers +1 or -1, got {ball_side!r}") from None
    if len(sides) != n or any(isinstance(s, bool) or s not in (1, -1) for s in sides):
        raise BadInputError(f"ball_side must be {n} numbers +1 or -1, got {ball_side!r}")
    sides = tuple(int(s) for s in sides)
    sb = None if setback is None else _finite_number(setback, "setback")
    if sb is not None and sb <= 0:
        raise BadInputError(f"setback must be positive (a length along the edges), got {setback!r}")
    p = None
    if near is not None:
        try:
            p = np.asarray(near, dtype=float).reshape(3)
        except (TypeError, ValueError):
            raise BadInputError(f"near must be three numbers, got {near!r}") from None
        if not np.all(np.isfinite(p)):
            raise BadInputError(f"near must be three finite numbers, got {near!r}")
    tol = _finite_number(tolerance, "tolerance")
    if tol <= 0:
        raise BadInputError(f"tolerance must be positive, got {tolerance!r}")
    return qs, rs, sides, sb, p, tol


def _scale(qs: Sequence[Quadric], radii: Sequence[float]) -> float:
    s = max(radii)
    for q in qs:
        s = max(s, float(np.linalg.norm(q.frame.origin)))
        for name in ("radius", "major_radius"):
            if hasattr(q, name):
                s = max(s, getattr(q, name))
    return max(s, 1.0)


# --------------------------------------------------------------------------- the vertex ball


def corner_point(quadrics: Sequence[Quadric], ball_side: Sequence[int], radius: float,
                 near: Any = None) -> np.ndarray:
    """The ball centre at signed distance ``ball_side[k] * radius`` from each face.

    Planes: the linear system ``n_k . x = n_k . o_k + s_k r`` (BadInputError when the normals do not
    span space: the faces do not meet at a vertex), by least squares for more than three faces,
    UnsupportedError if no ball touches them all.  Otherwise Newton on the signed distances
    (gradients = unit normals; least squares for more than three) from ``near`` (else the mean of
    the frames' origins); NoContactError if it does not converge to 1e-12 of the model scale.
    """
    qs = list(quadrics)
    sides = list(ball_side)
    scale = _scale(qs, [radius])
    what = "three" if len(qs) == 3 else f"{len(qs)}"

    def residual(x: np.ndarray) -> np.ndarray:
        return np.array([float(q.signed_distance(x)) - s * radius for q, s in zip(qs, sides)])

    if all(isinstance(q, Plane) for q in qs):
        n = np.array([q.frame.z_dir for q in qs])
        rhs = np.array([float(q.frame.z_dir @ q.frame.origin) + s * radius for q, s in zip(qs, sides)])
        if np.linalg.svd(n, compute_uv=False)[-1] <= 1e-9:
            raise BadInputError(f"the {what} planes do not meet in a single point (their normals are linearly "
                                "dependent): there is no vertex to blend")
        x = np.linalg.lstsq(n, rhs, rcond=None)[0]
        if not np.all(np.abs(residual(x)) <= 1e-12 * scale):
            raise UnsupportedError(f"no ball of radius {radius:g} touches all {what} planes (largest miss "
                                   f"{np.max(np.abs(residual(x))):.3g}); corners of more than three faces need a "
                                   "ball tangent to all of them")
        return x
    x = (np.asarray(near, dtype=float) if near is not None
         else np.mean([q.frame.origin for q in qs], axis=0))
    for _ in range(60):
        f = residual(x)
        jac = np.array([np.asarray(q.normal(x), dtype=float).reshape(3) for q in qs])
        if np.linalg.svd(jac, compute_uv=False)[-1] <= 1e-9:
            raise BadInputError(f"the {what} surfaces' normals are linearly dependent near the corner: they do "
                                "not meet at a vertex there")
        step = np.linalg.lstsq(jac, f, rcond=None)[0]
        x = x - step
        if np.linalg.norm(step) <= 1e-14 * scale:
            break
    f = residual(x)
    if not np.all(np.abs(f) <= 1e-12 * scale):
        raise NoContactError(f"no ball of radius {radius:g} touches the {what} surfaces near the start point "
                             f"(residual {np.max(np.abs(f)):.3g}); give 'near' close to the vertex")
    return x


def _foot(q: Quadric, x: np.ndarray) -> np.ndarray:
    foot, _ = q.closest_point(x)
    return np.asarray(foot, dtype=float).reshape(3)


# --------------------------------------------------------------------------- the sphere triangle


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def sphere_triangle(centre: Any, radius: float, t0: Any, t1: Any, t2: Any) -> NurbsSurface:
    """The spherical triangle with vertices t0, t1, t2 (on the sphere) bounded by the shorter
    great-circle arcs, as an exact rational patch (module docstring): v = 0 is the arc t0 -> t1,
    u = u0 the arc t0 -> t2, u = u1 the arc t1 -> t2, the edge v = 1 collapsed to t2.  Degree
    (2, 2); u is the angle along t0 -> t1 in arcs of at most 120 degrees.  Raises UnsupportedError
    when a weight would not be positive (a side of 180 degrees or more)."""
    c = np.asarray(centre, dtype=float)
    a0, a1, b = (_unit(np.asarray(t, dtype=float) - c) for t in (t0, t1, t2))
    e2 = a1 - (a1 @ a0) * a0
    if np.linalg.norm(e2) <= 1e-12:
        raise UnsupportedError("two vertices of the spherical triangle coincide or are antipodal")
    e2 = _unit(e2)
    theta = math.atan2(float(a1 @ e2), float(a1 @ a0))
    arc = circle_arc_nurbs(0.0, theta)
    w = arc.weights
    a = w[:, None] * (arc.poles[:, 0, None] * a0 + arc.poles[:, 1, None] * e2)  # homogeneous unit arc
    kw = 0.5 * (w + a @ b)
    if not np.all(kw > 0):
        raise UnsupportedError("the spherical triangle is too large for one patch (a side reaches 180 degrees)")
    hom = np.empty((w.size, 3, 4))
    hom[:, 0, :3], hom[:, 0, 3] = a, w
    hom[:, 1, :3], hom[:, 1, 3] = 0.5 * (a + w[:, None] * b), kw
    hom[:, 2, :3], hom[:, 2, 3] = kw[:, None] * b, kw
    weights = hom[..., 3]
    poles = c + radius * hom[..., :3] / weights[..., None]
    poles[:, 2] = c + radius * b  # the collapsed edge, exactly one point
    return NurbsSurface((2, 2), arc.knots, arc.mults, [0.0, 1.0], [3, 3], poles, weights)


# --------------------------------------------------------------------------- transitions


def _mul(f: np.ndarray, g: np.ndarray) -> np.ndarray:
    return bezier.product(f, g, max_degree=10 ** 6)


def _elev(f: np.ndarray, deg: int) -> np.ndarray:
    n = f.shape[0] - 1
    return f if n == deg else bezier.elevate(f, deg - n, max_degree=10 ** 6)


def _sub(f: np.ndarray, g: np.ndarray) -> np.ndarray:
    d = max(f.shape[0], g.shape[0]) - 1
    return _elev(f, d) - _elev(g, d)


def _add(f: np.ndarray, g: np.ndarray) -> np.ndarray:
    d = max(f.shape[0], g.shape[0]) - 1
    return _elev(f, d) + _elev(g, d)


def _dot(f: np.ndarray, g: np.ndarray) -> np.ndarray:
    return sum(_mul(f[:, k], g[:, k]) for k in range(3))


def transition_surface(spine: np.ndarray, radius: np.ndarray, a_dir: Any, b_dir: Any) -> NurbsSurface:
    """Exact canal patch of a polynomial Bezier spine (poles (n+1, 3)) and radius (poles (n+1,))
    between the contact points ``m + r A`` and ``m + r B`` with *constant* unit Gauss images A, B
    (the case of two planar faces), u in [0, 1] the spine parameter, v in [0, 1] from A to B.

    The section's unit normals run on the circle ``N.a = b`` (a = m', b = -r') through A and B (both
    on it: ``A.a = B.a = b`` for a ball touching both planes).  Homogeneous arc control points
    ``(kappa g A, kappa g), (delta n, delta^2), (delta^2 B, delta^2)`` with ``g = |a|^2 - b^2``,
    ``delta = a.(A x B)``, ``n = b (A x B) + (B - A) x a`` (so the chord's pole is n / delta) and the
    constant ``kappa = 4 |A x B|^2 / |A + B|^2``: writing ``a = alpha1 (A + B)/|A + B| + alpha3
    (A x B)/|A x B|`` gives ``cos^2(half angle) = 1 - |A - B|^2 |a|^2/(4 g) = delta^2/(kappa g)``, the
    shape invariant ``w1^2/(w0 w2)``.  Then ``x = m + r N``: degree ``3n - 2`` in u (7 for a cubic
    spine), 2 in v.  Weights are checked positive (UnsupportedError otherwise)."""
    s = np.asarray(spine, dtype=float)
    r = np.asarray(radius, dtype=float)
    A, B = np.asarray(a_dir, dtype=float), np.asarray(b_dir, dtype=float)
    a = bezier.hodograph(s)                     # m'
    bb = -bezier.hodograph(r)                   # -r'
    axb = np.cross(A, B)
    kappa = 4.0 * float(axb @ axb) / float((A + B) @ (A + B))
    delta = a @ axb
    n = _mul(bb, axb[None, :].copy()) + np.cross(B - A, a)
    g = _sub(_dot(a, a), _mul(bb, bb))
    d2 = _mul(delta, delta)
    cols = [(kappa * _mul(g, A[None, :].copy()), kappa * g), (_mul(delta, n), d2), (_mul(d2, B[None, :].copy()), d2)]
    total = 2 * (s.shape[0] - 2) + s.shape[0] - 1
    hom = np.empty((total + 1, 3, 4))
    for j, (num, wt) in enumerate(cols):
        pt = _add(_mul(wt, s), _mul(r, num))    # W m + r (W N)
        hom[:, j, :3] = _elev(pt, total)
        hom[:, j, 3] = _elev(wt, total)
    weights = hom[..., 3]
    if not np.all(weights > 0):
        raise UnsupportedError("the transition's weights are not all positive (an arc near 180 degrees)")
    poles = hom[..., :3] / weights[..., None]
    return NurbsSurface((total, 2), [0.0, 1.0], [total + 1, total + 1], [0.0, 1.0], [3, 3], poles, weights)


_FIT_DEGREE = 5


def _bisector_spine(qi: Quadric, qj: Quadric, si: int, sj: int, p0: np.ndarray, t0: np.ndarray,
                    c: np.ndarray, t1: np.ndarray) -> Any:
    """The spine of a transition on curved faces: the cubic Hermite curve from p0 (tangent t0) to c
    (tangent t1), each point pushed along the gradient of ``f = s_i sd_i - s_j sd_j`` onto the set
    f = 0 of balls touching both faces (Newton).  The end tangents are tangent to that set, so they
    survive the projection.  Returns ``spine(t) -> points`` (vectorised, any real t)."""
    def spine(t: np.ndarray) -> np.ndarray:
        t = np.asarray(t, dtype=float)[:, None]
        h00, h10 = 2 * t ** 3 - 3 * t ** 2 + 1, t ** 3 - 2 * t ** 2 + t      # cubic Hermite basis
        h01, h11 = -2 * t ** 3 + 3 * t ** 2, t ** 3 - t ** 2
        x = h00 * p0 + h10 * t0 + h01 * c + h11 * t1
        for _ in range(8):
            f = (si * np.asarray(qi.signed_distance(x), dtype=float)
                 - sj * np.asarray(qj.signed_distance(x), dtype=float))
            g = si * np.asarray(qi.normal(x), dtype=float) - sj * np.asarray(qj.normal(x), dtype=float)
            x = x - (f / np.sum(g * g, axis=-1))[:, None] * g
        return x
    return spine


def _fd(fn: Any, t: np.ndarray, h: float = 1e-4) -> np.ndarray:
    """Fourth-order central difference of a vectorised function of t."""
    return (fn(t - 2 * h) - 8 * fn(t - h) + 8 * fn(t + h) - fn(t + 2 * h)) / (12 * h)


def _curved_columns(qi: Quadric, qj: Quadric, si: int, spine: Any, t: np.ndarray) -> np.ndarray:
    """Exact homogeneous section control points at t, shape (len(t), 3, 4): the arc from the contact
    on qi to the contact on qj on the characteristic circle, weights ``(1/cos^2 h, 1, 1)`` and middle
    point ``m + r n/delta`` (the formula of :func:`transition_surface` with its column divided by
    delta^2; A, B the unit vectors to the contacts, now varying with t)."""
    radius = lambda tt: si * np.asarray(qi.signed_distance(spine(tt)), dtype=float)  # noqa: E731
    m = spine(t)
    r = radius(t)
    a = _fd(spine, t)
    b = -_fd(radius, t)
    A = (np.asarray(qi.closest_point(m)[0], dtype=float) - m) / r[:, None]
    B = (np.asarray(qj.closest_point(m)[0], dtype=float) - m) / r[:, None]
    axb = np.cross(A, B)
    kappa = 4.0 * np.sum(axb * axb, -1) / np.sum((A + B) ** 2, -1)
    delta = np.sum(a * axb, -1)
    n = b[:, None] * axb + np.cross(B - A, a)
    g = np.sum(a * a, -1) - b * b
    w0 = kappa * g / delta ** 2
    out = np.empty((len(t), 3, 4))
    out[:, 0, :3], out[:, 0, 3] = w0[:, None] * (m + r[:, None] * A), w0
    out[:, 1, :3], out[:, 1, 3] = m + r[:, None] * n / delta[:, None], 1.0
    out[:, 2, :3], out[:, 2, 3] = m + r[:, None] * B, 1.0
    return out


def _rational_quadratic(cols: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Points of the rational quadratics with homogeneous control points cols (..., 3, 4) at v."""
    bern = np.stack([(1 - v) ** 2, 2 * v * (1 - v), v ** 2], axis=-1)          # (nv, 3)
    hom = np.einsum("vj,tjc->tvc", bern, cols)
    return hom[..., :3] / hom[..., 3:]


def curved_transition(qi: Quadric, qj: Quadric, si: int, sj: int, p0: np.ndarray, t0: np.ndarray,
                      c: np.ndarray, t1: np.ndarray, tolerance: float) -> tuple[NurbsSurface, float, int]:
    """Transition canal surface between two curved faces (not exact): the spine of
    :func:`_bisector_spine`, radius the distance to the faces, sections the exact rational arcs of
    :func:`_curved_columns` at samples, their homogeneous control points interpolated in t by
    quintic not-a-knot splines (scipy ``make_interp_spline``) on 2^k + 1 uniform samples, k grown
    until the deviation from the exact sections at the midpoints (9 points per section) is at most
    tolerance / 10.  The end sections are interpolated, so the transition meets the edge blend's end
    arc and the vertex ball's side as those arcs (to rounding and the fit).
    Returns (surface, measured deviation, samples)."""
    from scipy.interpolate import make_interp_spline

    from .errors import ToleranceUnreachableError

    spine = _bisector_spine(qi, qj, si, sj, p0, t0, c, t1)
    v = np.linspace(0.0, 1.0, 9)
    for k in range(3, 10):
        ts = np.linspace(0.0, 1.0, 2 ** k + 1)
        cols = _curved_columns(qi, qj, si, spine, ts)
        spl = make_interp_spline(ts, cols.reshape(len(ts), 12), k=_FIT_DEGREE)
        mids = 0.5 * (ts[1:] + ts[:-1])
        exact = _rational_quadratic(_curved_columns(qi, qj, si, spine, mids), v)
        fitted = _rational_quadratic(spl(mids).reshape(len(mids), 3, 4), v)
        err = float(np.max(np.linalg.norm(exact - fitted, axis=-1)))
        if err <= 0.1 * tolerance:
            break
    else:
        raise ToleranceUnreachableError(f"the transition between the {qi.kind} and the {qj.kind} misses "
                                        f"{0.1 * tolerance:g} by {err:.3g} with 513 samples", limit=err)
    coef = spl.c.reshape(-1, 3, 4)
    if not np.all(coef[..., 3] > 0):
        raise UnsupportedError("the fitted transition has non-positive weights")
    knots, mults = np.unique(spl.t, return_counts=True)
    surf = NurbsSurface((_FIT_DEGREE, 2), knots, mults, [0.0, 1.0], [3, 3], coef[..., :3] / coef[..., 3:],
                        coef[..., 3])
    return surf, err, int(len(mids) * len(v))


# --------------------------------------------------------------------------- edge blends


def _edge_blend(qi: Quadric, qj: Quadric, others: Sequence[tuple[Quadric, int]], r: float, si: int, sj: int,
                at: np.ndarray, length: float) -> tuple[Any, Any, str, str]:
    """The exact blend of edge (qi, qj) through the ball centre ``at``, cut there and kept over
    ``length`` on the side away from the vertex (where the ball-side distances to the ``others``,
    the faces not on the edge, grow).  Returns (analytic or NURBS, range or trimmed NURBS, kind,
    cut side)."""
    face = _blend_face_near(qi, qj, r, si, sj, at, length)
    if not face.exact or face.kind not in ("cylinder", "torus", "pipe"):
        raise UnsupportedError(f"the edge blend between the {qi.kind} and the {qj.kind} is a {face.kind} "
                               "surface; corners are made on exact cylinder, torus and pipe edge blends")

    def gauge(p: np.ndarray) -> float:   # grows away from the vertex
        return sum(s * float(q.signed_distance(p)) for q, s in others)

    if face.kind == "pipe":
        dist, t = _spine_distance(face.spine, at)
        if dist > 1e-9 * max(1.0, r):
            raise NoContactError("the corner ball is not on the edge blend's spine")
        (a, b), _ = face.surface.domain
        eps = 1e-4 * (b - a)
        forward = gauge(face.spine.evaluate(min(t + eps, b))) > gauge(face.spine.evaluate(max(t - eps, a)))
        return face.surface, _split_u(face.surface, t, forward), "pipe", "u0" if forward else "u1"
    ana = face.analytic
    (ua, ub), (va, vb) = face.analytic_range
    f = ana.frame
    rel = at - f.origin
    if isinstance(ana, Cylinder):
        if abs(math.hypot(float(rel @ f.x_dir), float(rel @ f.y_dir))) > 1e-9 * max(1.0, r):
            raise NoContactError("the corner ball is not on the edge blend's spine")
        t = float(rel @ f.z_dir)
        eps = 1e-3 * r
        if gauge(f.origin + (t + eps) * f.z_dir) > gauge(f.origin + (t - eps) * f.z_dir):
            return ana, ((ua, ub), (t, t + length)), "cylinder", "v0"
        return ana, ((ua, ub), (t - length, t)), "cylinder", "v1"
    rho = ana.major_radius
    if math.hypot(math.hypot(float(rel @ f.x_dir), float(rel @ f.y_dir)) - rho, float(rel @ f.z_dir)) > \
            1e-9 * max(1.0, rho):
        raise NoContactError("the corner ball is not on the edge blend's spine")
    t = math.atan2(float(rel @ f.y_dir), float(rel @ f.x_dir))
    span = min(length / rho, 0.75 * math.pi)
    eps = 1e-3
    def pt(u: float) -> np.ndarray:
        return f.origin + rho * (math.cos(u) * f.x_dir + math.sin(u) * f.y_dir)

    if gauge(pt(t + eps)) > gauge(pt(t - eps)):
        return ana, ((t, t + span), (va, vb)), "torus", "u0"
    return ana, ((t - span, t), (va, vb)), "torus", "u1"


def _blend_face_near(qi: Quadric, qj: Quadric, r: float, si: int, sj: int, at: np.ndarray, length: float):
    """The rolling-ball blend face of (qi, qj) whose spine passes nearest ``at``."""
    from .rolling_ball import rolling_ball_blend

    half = 2.0 * length + 4.0 * r
    box = (at - half, at + half)
    try:
        blend = rolling_ball_blend((qi, qj), r, (si, sj), bounds=box, near=at)
    except RadiusTooLargeError as exc:
        raise RadiusTooLargeError(f"edge blend: {exc}", limit=exc.limit) from None
    return min(blend.faces, key=lambda f: _spine_distance(f.spine, at)[0])


def _spine_distance(spine, p: np.ndarray) -> tuple[float, float]:
    """(distance, parameter) of the point of a NURBS spine nearest p: dense sampling, then Newton
    on ``(S(t) - p).S'(t) = 0``."""
    a, b = spine.domain
    t = np.linspace(a, b, 2001)
    k = int(np.argmin(np.linalg.norm(spine.evaluate(t) - p, axis=1)))
    x = float(t[k])
    for _ in range(30):
        d = spine.derivatives(np.array([x]), 2)[:, 0]
        f = float((d[0] - p) @ d[1])
        fp = float(d[1] @ d[1] + (d[0] - p) @ d[2])
        if fp == 0.0:
            break
        x_new = min(max(x - f / fp, a), b)
        if abs(x_new - x) <= 1e-15 * (b - a):
            x = x_new
            break
        x = x_new
    return float(np.linalg.norm(spine.evaluate(np.array([x]))[0] - p)), x


def _split_u(surface: NurbsSurface, t: float, keep_after: bool) -> NurbsSurface:
    """The part u >= t (``keep_after``) or u <= t of a clamped NURBS surface, exactly: t inserted to
    full multiplicity (Boehm), the poles on that side kept."""
    from .bspline import insert_knot
    from .nurbs import flat_knots

    p = surface.degree[0]
    (a, b), _ = surface.domain
    if not a < t < b:
        raise NoContactError("the corner ball is at the end of the edge blend's spine")
    have = int(np.sum(np.isclose(surface.knots_u, t, rtol=0, atol=1e-14 * (b - a)) * surface.mults_u))
    s = insert_knot(surface, t, p - have, "u") if have < p else surface
    flat = flat_knots(s.knots_u, s.mults_u, p, False)
    first = int(np.argmax(np.isclose(flat, t, rtol=0, atol=1e-14 * (b - a))))
    if keep_after:
        fk = np.concatenate([[t] * (p + 1), flat[first + p:]])
        poles, w = s.poles[first - 1:], None if s.weights is None else s.weights[first - 1:]
    else:
        fk = np.concatenate([flat[:first], [t] * (p + 1)])
        poles, w = s.poles[:first], None if s.weights is None else s.weights[:first]
    knots, mults = np.unique(fk, return_counts=True)
    return NurbsSurface(s.degree, knots, mults, s.knots_v, s.mults_v, poles, w)


def _edge_face(k: int, ana: Any, rng: Any) -> CornerFace:
    if isinstance(ana, NurbsSurface):   # a pipe: rng is the trimmed NURBS itself
        return CornerFace(rng, "pipe", "edge", True, k)
    return CornerFace(ana.to_nurbs(rng[0], rng[1]), ana.kind, "edge", True, k, ana, rng)


def _contact_sides(kind: str) -> tuple[str, str]:
    """Sides of an edge-blend face on its quadric 0 and 1 (cylinder: across u; torus, pipe: across v)."""
    return ("u0", "u1") if kind == "cylinder" else ("v0", "v1")


# --------------------------------------------------------------------------- the constructions


def _others(qs, sides, k):
    n = len(qs)
    return [(qs[m], sides[m]) for m in range(n) if m not in (k, (k + 1) % n)]


def _sphere_polygon(c: np.ndarray, R: float, feet: Sequence[np.ndarray], first: int):
    """The spherical polygon of the vertex ball bounded by the great arcs feet[k] -> feet[k+1]: one
    triangle for three faces, else a fan of triangles (feet[k], feet[k+1], p) about the point p of
    the ball in the mean direction of the contacts.  Returns (faces, internal boundaries, the
    (face index, side) of arc k); indices start at ``first``."""
    n = len(feet)
    if n == 3:
        tri = CornerFace(sphere_triangle(c, R, *feet), "sphere", "corner", True)
        return [tri], [], {0: (first, "v0"), 1: (first, "u1"), 2: (first, "u0")}
    dirs = np.array([_unit(f - c) for f in feet])
    p = c + R * _unit(dirs.sum(axis=0))
    faces = [CornerFace(sphere_triangle(c, R, feet[k], feet[(k + 1) % n], p), "sphere", "corner", True)
             for k in range(n)]
    inner = []
    for k in range(n):
        inner += [Boundary(first + k, "u1", ("face", first + (k + 1) % n)),
                  Boundary(first + (k + 1) % n, "u0", ("face", first + k))]
    return faces, inner, {k: (first + k, "v0") for k in range(n)}


def _sphere_corner(qs, rs, sides, near, length):
    n = len(qs)
    r = rs[0]
    c = corner_point(qs, sides, r, near)
    feet = [_foot(q, c) for q in qs]
    edges, bnds = [], []
    cut_sides = []
    for k in range(n):
        i, j = k, (k + 1) % n
        ana, rng, kind, cut = _edge_blend(qs[i], qs[j], _others(qs, sides, k), r, sides[i], sides[j], c, length)
        edges.append(_edge_face(k, ana, rng))
        s0, s1 = _contact_sides(kind)
        bnds += [Boundary(k, s0, ("quadric", i)), Boundary(k, s1, ("quadric", j))]
        cut_sides.append(cut)
    faces, inner, arc = _sphere_polygon(c, r, feet, n)
    bnds += inner
    for k in range(n):
        t, side = arc[k]
        bnds += [Boundary(t, side, ("face", k)), Boundary(k, cut_sides[k], ("face", t))]
    return edges, faces, bnds, (c, r)


def _plane_normals(qs, sides):
    """Unit gradients g_k of the ball-side distances ``s_k sd_k`` of planes; -g_k is the unit vector
    from a ball centre to its contact with plane k."""
    return [s * q.frame.z_dir for q, s in zip(qs, sides)]


def _torus_case(qs, rs, sides) -> tuple[int, int, int] | None:
    """(a, b, c) edges when the torus corner applies: rs[a] == rs[b] < rs[c], planar faces, the
    shared face F of a and b perpendicular to the other two."""
    if not all(isinstance(q, Plane) for q in qs):
        return None
    for a in range(3):
        b, c = (a + 1) % 3, (a + 2) % 3
        if abs(rs[a] - rs[b]) <= 1e-12 * max(rs) and rs[c] > rs[a] * (1 + 1e-12):
            f = qs[b]                    # edges a = (a, a+1) and b = (a+1, a+2) share face a+1
            g, h = qs[a], qs[c]
            if abs(f.frame.z_dir @ g.frame.z_dir) <= 1e-12 and abs(f.frame.z_dir @ h.frame.z_dir) <= 1e-12:
                return a, b, c
    return None


def _torus_corner(qs, rs, sides, case, length):
    a, b, c_edge = case
    fi, gi, hi = b, a, (b + 1) % 3     # F shared; edge a = (G, F), edge b = (F, H), edge c = (H, G)
    r, r3 = rs[a], rs[c_edge]
    g = _plane_normals(qs, sides)
    # o: on C's axis (distance r3 from G and H) in the plane of the r-ball centres (distance r from F)
    n = np.array([q.frame.z_dir for q in qs])
    rhs = np.array([float(q.frame.z_dir @ q.frame.origin) for q in qs])
    rhs[gi] += sides[gi] * r3
    rhs[hi] += sides[hi] * r3
    rhs[fi] += sides[fi] * r
    o = np.linalg.solve(n, rhs)
    rho = r3 - r
    u_g, u_h, u_f = -g[gi], -g[hi], -g[fi]
    z = -u_f                                   # F's contact is at v = -pi/2, C's at v = 0
    first, second, e_first, e_second = u_g, u_h, a, b
    if float(np.cross(z, u_g) @ u_h) < 0:      # u must turn from the first to the second edge
        first, second, e_first, e_second = u_h, u_g, b, a
    frame = Frame.from_axes(o, first, np.cross(z, first), z)
    phi = math.atan2(float(second @ frame.y_dir), float(second @ frame.x_dir))
    rng = ((0.0, phi), (-0.5 * math.pi, 0.0))
    # rho < r (a spindle torus, Krasauskas's corner before the shift) is fine: the patch used has
    # distance rho + r cos v >= rho > 0 from the axis; the Torus type only holds ring tori
    torus = Torus.from_frame(frame, rho, r) if rho > r else None
    edges, bnds, cuts = [None, None, None], [], [None, None, None]
    for k, at in ((a, o + rho * u_g), (b, o + rho * u_h), (c_edge, o)):
        i, j, m = k, (k + 1) % 3, (k + 2) % 3
        ana, erng, kind, cut = _edge_blend(qs[i], qs[j], [(qs[m], sides[m])], rs[k], sides[i], sides[j], at, length)
        edges[k] = _edge_face(k, ana, erng)
        s0, s1 = _contact_sides(kind)
        bnds += [Boundary(k, s0, ("quadric", i)), Boundary(k, s1, ("quadric", j))]
        cuts[k] = cut
    face = CornerFace(_torus_patch(frame, rho, r, *rng), "torus", "corner", True, None, torus,
                      rng if torus is not None else None)
    t = 3
    bnds += [Boundary(t, "u0", ("face", e_first)), Boundary(e_first, cuts[e_first], ("face", t)),
             Boundary(t, "u1", ("face", e_second)), Boundary(e_second, cuts[e_second], ("face", t)),
             Boundary(t, "v0", ("quadric", fi)),
             Boundary(t, "v1", ("face", c_edge)), Boundary(c_edge, cuts[c_edge], ("face", t))]
    return edges, [face], bnds, (o, r)


def _torus_patch(frame: Frame, rho: float, r: float, u_range, v_range) -> NurbsSurface:
    """Exact patch of ``O + (rho + r cos v) C(u) + r sin v Z`` (any rho > 0, also a spindle torus):
    circle arc in u times the arc generatrix in v, ``w_ij = w_i w_j`` (bspline_digest.md 13)."""
    cu = circle_arc_nurbs(*u_range)
    cv = circle_arc_nurbs(*v_range)
    circ = cu.poles[:, 0, None] * frame.x_dir + cu.poles[:, 1, None] * frame.y_dir
    a = rho + r * cv.poles[:, 0]
    b = r * cv.poles[:, 1]
    poles = frame.origin + a[None, :, None] * circ[:, None, :] + b[None, :, None] * frame.z_dir
    weights = cu.weights[:, None] * cv.weights[None, :]
    return NurbsSurface((2, 2), cu.knots, cu.mults, cv.knots, cv.mults, poles, weights)


def _march(spine: Any, t_start: float, distance: float, away: Any) -> tuple[np.ndarray, np.ndarray]:
    """The point of a NURBS spine at arc length ``distance`` from ``spine(t_start)`` on the side
    where ``away(point)`` grows, and the unit tangent there pointing that way."""
    a, b = spine.domain
    eps = 1e-6 * (b - a)
    sign = 1.0 if away(spine.evaluate(np.array([min(t_start + eps, b)]))[0]) > \
        away(spine.evaluate(np.array([max(t_start - eps, a)]))[0]) else -1.0
    ts = np.linspace(t_start, b if sign > 0 else a, 4001)
    pts = spine.evaluate(ts)
    arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    if arc[-1] < distance:
        raise BadInputError(f"the edge blend is shorter than the setback {distance:g} beyond the corner")
    t = float(np.interp(distance, arc, ts))
    d = spine.derivatives(np.array([t]), 1)[:, 0]
    return d[0], sign * d[1] / np.linalg.norm(d[1])


def _transition(qs, sides, planar, k, others, away, r, R, c, u_i, u_j, e, lam, length, tolerance):
    """One transition of edge k with setback lam: (surface, start point on the r-spine, reason it
    is unusable or "", fit deviation, fit samples)."""
    n = len(qs)
    i, j = k, (k + 1) % n
    err, ns = 0.0, 0
    tt = np.linspace(0.0, 1.0, 201)[:-1]
    if planar:
        g = _plane_normals(qs, sides)
        w = np.linalg.solve(np.array([g[i], g[j], e]), np.array([1.0, 1.0, 0.0]))
        q_pt = c + (r - R) * w
        ctrl = np.array([q_pt + lam * e, q_pt + 0.5 * lam * e, c + 0.5 * lam * e, c])
        spine_pts = bezier.de_casteljau(ctrl, tt)
        law = bezier.de_casteljau(np.array([r, r, R, R]), tt)
        surf = transition_surface(ctrl, np.array([r, r, R, R]), u_i, u_j)
        at = ctrl[0]
    else:
        face = _blend_face_near(qs[i], qs[j], r, sides[i], sides[j], c, length + lam)
        _, t_near = _spine_distance(face.spine, c)
        at, tau = _march(face.spine, t_near, lam, away)
        scale = float(np.linalg.norm(at - c))
        surf, err, ns = curved_transition(qs[i], qs[j], sides[i], sides[j], at, -scale * tau, c, -scale * e,
                                          tolerance)
        spine_pts = _bisector_spine(qs[i], qs[j], sides[i], sides[j], at, -scale * tau, c, -scale * e)(tt)
        law = sides[i] * np.asarray(qs[i].signed_distance(spine_pts), dtype=float)
    # the transition's balls must stay on the ball side of the other faces
    for q, s in others:
        margin = s * np.asarray(q.signed_distance(spine_pts), dtype=float) - law
        if np.min(margin) < -1e-12 * R:
            return surf, at, "cuts another face", err, ns
    if fold_measure(surf) <= 0:
        return surf, at, "folds (its balls are larger than the bend of its spine)", err, ns
    return surf, at, "", err, ns


def _spherical_corner(qs, rs, sides, setback, vertex_radius, length, near, tolerance):
    n = len(qs)
    planar = all(isinstance(q, Plane) for q in qs)
    R = float(np.median(rs)) if vertex_radius is None else float(vertex_radius)
    c = corner_point(qs, sides, R, near)
    feet = [_foot(q, c) for q in qs]
    edges, bnds, pending = [], [], []
    fit_err, fit_samples = 0.0, 0
    for k in range(n):
        i, j = k, (k + 1) % n
        others = _others(qs, sides, k)

        def away(p: np.ndarray) -> float:
            return sum(s * float(q.signed_distance(p)) for q, s in others)

        r = rs[k]
        u_i, u_j = _unit(feet[i] - c), _unit(feet[j] - c)
        e = _unit(np.cross(u_i, u_j))
        if away(c + 1e-6 * R * e) < away(c - 1e-6 * R * e):
            e = -e                                    # away from the vertex: the other faces recede
        surf = None
        if abs(r - R) <= 1e-12 * R:
            at = c
        else:
            # without a given setback, longer transitions are tried where a short one folds (its balls
            # are larger than the spine's bend) or cuts another face
            tries = [setback] if setback is not None else [m * max(3.0 * abs(r - R), R) for m in (1, 2, 4)]
            for lam in tries:
                surf, at, why, err, ns = _transition(qs, sides, planar, k, others, away, r, R, c, u_i, u_j, e,
                                                     lam, length, tolerance)
                if not why:
                    break
            if why:
                raise BadInputError(f"edge {k}: the transition from radius {r:g} to the vertex ball {R:g} {why} "
                                    f"with setback {lam:g}; give a larger setback (without one the corner uses "
                                    f"max(3 |r - R|, R) = {max(3.0 * abs(r - R), R):g} here, doubled where that "
                                    "folds) or another vertex_radius")
            fit_err, fit_samples = max(fit_err, err), fit_samples + ns
        ana, rng, kind, cut = _edge_blend(qs[i], qs[j], others, r, sides[i], sides[j], at, length)
        edges.append(_edge_face(k, ana, rng))
        s0, s1 = _contact_sides(kind)
        bnds += [Boundary(k, s0, ("quadric", i)), Boundary(k, s1, ("quadric", j))]
        pending.append((k, surf, cut))
    corner, trans_index = [], {}
    for k, surf, cut in pending:
        if surf is None:
            continue
        idx = n + len(corner)
        corner.append(CornerFace(surf, "transition", "corner", planar, k))
        trans_index[k] = idx
        bnds += [Boundary(idx, "v0", ("quadric", k)), Boundary(idx, "v1", ("quadric", (k + 1) % n)),
                 Boundary(idx, "u0", ("face", k)), Boundary(k, cut, ("face", idx))]
    faces, inner, arc = _sphere_polygon(c, R, feet, n + len(corner))
    bnds += inner
    for k, surf, cut in pending:
        t, side = arc[k]
        if surf is None:
            bnds += [Boundary(t, side, ("face", k)), Boundary(k, cut, ("face", t))]
        else:
            bnds += [Boundary(t, side, ("face", trans_index[k])), Boundary(trans_index[k], "u1", ("face", t))]
    corner += faces
    _check_contacts_apart(n, corner, trans_index, R)
    return edges, corner, bnds, (c, R), (fit_err, fit_samples)


def _check_contacts_apart(n, corner, trans_index, R):
    """On each face, the contact curves of the two transitions that end at the vertex ball's contact
    point must not cross before they get there."""
    curves = {}
    for k, idx in trans_index.items():
        surf = corner[idx - n].surface
        t = np.linspace(0.0, 0.97, 98)
        curves[(k, k)] = surf.evaluate(t, np.zeros_like(t))
        curves[(k, (k + 1) % n)] = surf.evaluate(t, np.ones_like(t))
    for face in range(n):
        mine = [v for (k, f), v in curves.items() if f == face]
        if len(mine) == 2:
            d = np.linalg.norm(mine[0][:, None, :] - mine[1][None, :, :], axis=-1)
            if float(d.min()) <= 1e-6 * R:
                raise BadInputError(f"the two transitions' contact curves cross on face {face}; give a larger "
                                    "setback or another vertex_radius")


# --------------------------------------------------------------------------- measurement


def _side_params(surface: NurbsSurface, side: str, n: int) -> tuple[np.ndarray, np.ndarray]:
    (a, b), (c, d) = surface.domain
    t = np.linspace(0.0, 1.0, n)
    if side[0] == "u":
        return np.full(n, a if side == "u0" else b), c + (d - c) * t
    return a + (b - a) * t, np.full(n, c if side == "v0" else d)


def _gauss_newton(surface: NurbsSurface, pts: np.ndarray, u: np.ndarray,
                  v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    (a, b), (c, d) = surface.domain
    for _ in range(40):
        dd = surface.derivatives(u, v, 1)
        res = pts - dd[0, 0]
        su, sv = dd[1, 0], dd[0, 1]
        m11 = np.sum(su * su, -1)
        m12 = np.sum(su * sv, -1)
        m22 = np.sum(sv * sv, -1)
        r1 = np.sum(su * res, -1)
        r2 = np.sum(sv * res, -1)
        det = m11 * m22 - m12 * m12
        ok = det > 1e-300
        du = np.where(ok, (m22 * r1 - m12 * r2) / np.where(ok, det, 1.0), 0.0)
        dv = np.where(ok, (m11 * r2 - m12 * r1) / np.where(ok, det, 1.0), 0.0)
        u_new = np.clip(u + du, a, b)
        v_new = np.clip(v + dv, c, d)
        moved = max(float(np.max(np.abs(u_new - u))) / (b - a), float(np.max(np.abs(v_new - v))) / (d - c))
        u, v = u_new, v_new
        if moved <= 1e-14:
            break
    return u, v


def _project(surface: NurbsSurface, pts: np.ndarray, grid: int = 48) -> tuple[np.ndarray, np.ndarray]:
    """Parameters of the closest points of ``surface`` to ``pts``: nearest sample of a grid, then
    Gauss-Newton clamped to the domain; points left farther than 1e-9 (relative) start again from a
    three times denser grid (a start in the wrong basin near a collapsed edge)."""
    (a, b), (c, d) = surface.domain
    scale = max(1.0, float(np.max(np.abs(pts))))
    u = np.empty(len(pts))
    v = np.empty(len(pts))
    todo = np.arange(len(pts))
    for g in (grid, 3 * grid):
        gu, gv = np.meshgrid(np.linspace(a, b, g), np.linspace(c, d, g), indexing="ij")
        gp = surface.evaluate(gu, gv).reshape(-1, 3)
        idx = np.argmin(np.linalg.norm(pts[todo, None, :] - gp[None, :, :], axis=-1), axis=1)
        uu, vv = _gauss_newton(surface, pts[todo], gu.ravel()[idx].copy(), gv.ravel()[idx].copy())
        u[todo], v[todo] = uu, vv
        far = np.linalg.norm(surface.evaluate(uu, vv) - pts[todo], axis=-1) > 1e-9 * scale
        todo = todo[far]
        if todo.size == 0:
            break
    return u, v


def boundary_samples(corner: CornerBlend, n: int = 41) -> list[dict]:
    """For each :class:`Boundary`: the sample parameters on its face (``u``, ``v``), the points, and
    on the target the projected parameters (faces) or None (quadrics)."""
    out = []
    faces = corner.faces
    for bd in corner.boundaries:
        surf = faces[bd.face].surface
        u, v = _side_params(surf, bd.side, n)
        pts = surf.evaluate(u, v)
        rec = {"boundary": bd, "u": u, "v": v, "points": pts, "target_uv": None}
        if bd.target[0] == "face":
            rec["target_uv"] = _project(faces[bd.target[1]].surface, pts)
        out.append(rec)
    return out


def _angle_deg(n1: np.ndarray, n2: np.ndarray) -> np.ndarray:
    """Angle between the tangent planes (orientation-free), degrees."""
    cr = np.linalg.norm(np.cross(n1, n2), axis=-1)
    dt = np.abs(np.sum(n1 * n2, axis=-1))
    return np.degrees(np.arctan2(cr, dt))


def measure_corner(corner: CornerBlend, n: int = 41,
                   samples: list[dict] | None = None) -> tuple[float, float, list[dict]]:
    """(gap_max, g1_max_deg, per-boundary records) over all shared boundaries (module docstring)."""
    faces = corner.faces
    samples = samples if samples is not None else boundary_samples(corner, n)
    gap, g1, recs = 0.0, 0.0, []
    for s in samples:
        bd = s["boundary"]
        _, na = surface_points_normals(faces[bd.face].surface, s["u"], s["v"])
        if bd.target[0] == "quadric":
            q = corner.quadrics[bd.target[1]]
            gaps = np.abs(np.asarray(q.signed_distance(s["points"]), dtype=float))
            nb = np.asarray(q.normal(s["points"]), dtype=float)
        else:
            tsurf = faces[bd.target[1]].surface
            tu, tv = s["target_uv"]
            pb, nb = surface_points_normals(tsurf, tu, tv)
            gaps = np.linalg.norm(pb - s["points"], axis=-1)
        ang = _angle_deg(na, nb)
        recs.append({"face": bd.face, "side": bd.side, "target": list(bd.target), "gap": float(gaps.max()),
                     "g1_deg": float(ang.max())})
        gap, g1 = max(gap, float(gaps.max())), max(g1, float(ang.max()))
    return gap, g1, recs


def fold_measure(surface: NurbsSurface, n: int = 61) -> float:
    """Smallest ``n . n_ref`` of the unit normals on an n x n grid (n_ref at the domain centre):
    positive means the normal never flips (no fold)."""
    (a, b), (c, d) = surface.domain
    uu, vv = np.meshgrid(np.linspace(a, b, n), np.linspace(c, d, n), indexing="ij")
    _, nn = surface_points_normals(surface, uu, vv)
    _, ref = surface_points_normals(surface, np.array([0.5 * (a + b)]), np.array([0.5 * (c + d)]))
    return float(np.min(nn.reshape(-1, 3) @ ref[0]))


def _check_radius_limits(qs, rs, sides) -> None:
    """RadiusTooLargeError (limit = the largest radius that fits) when an edge's radius exceeds the
    largest radius of its exact rolling-ball blend (:func:`kernel.rolling_ball.max_radius`: the
    offsets stop meeting or the blend self-intersects)."""
    from .rolling_ball import max_radius

    bad = []
    for k in range(len(qs)):
        i, j = k, (k + 1) % len(qs)
        if isinstance(qs[i], Plane) and isinstance(qs[j], Plane):
            continue
        try:
            limit = max_radius((qs[i], qs[j]), (sides[i], sides[j]), start=rs[k])
        except (UnsupportedError, BadInputError):
            continue
        if limit is not None and rs[k] >= limit:
            bad.append((limit, f"radius {rs[k]:g} of edge {k} (between the {qs[i].kind} and the {qs[j].kind}) "
                               f"is too large: the largest radius that fits there is {limit:.12g}"))
    if bad:
        raise RadiusTooLargeError("; ".join(m for _, m in bad), limit=min(lim for lim, _ in bad))


# --------------------------------------------------------------------------- edge lengths


def _check_edge_lengths_input(edge_lengths: Any, n: int) -> tuple[float, ...] | None:
    """None, or n lengths (inf for an entry None or inf: that edge is unbounded)."""
    if edge_lengths is None:
        return None
    try:
        ls = tuple(edge_lengths)
    except TypeError:
        raise BadInputError(f"edge_lengths must be {n} positive lengths (one per edge k between surfaces k and "
                            f"k + 1), or None, got {edge_lengths!r}") from None
    if len(ls) != n:
        raise BadInputError(f"edge_lengths must be {n} positive lengths (one per edge k between surfaces k and "
                            f"k + 1) for {n} surfaces, got {edge_lengths!r}")
    out = []
    for k, v in enumerate(ls):
        if v is None:
            out.append(math.inf)
            continue
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)) or math.isnan(float(v)):
            raise BadInputError(f"edge_lengths[{k}] must be a number (or None for an unbounded edge), got {v!r}")
        if not float(v) > 0:
            raise BadInputError(f"edge_lengths[{k}] must be positive, got {v!r}")
        out.append(float(v))
    return tuple(out)


def _on_both(qa: Quadric, qb: Quadric, x: np.ndarray, scale: float) -> np.ndarray:
    """x moved onto the intersection curve of qa and qb: Newton with the minimum-norm step on the
    two signed distances (their gradients are the unit normals)."""
    for _ in range(12):
        f = np.array([float(qa.signed_distance(x)), float(qb.signed_distance(x))])
        if np.max(np.abs(f)) <= 1e-15 * scale:
            break
        jac = np.array([np.asarray(qa.normal(x), dtype=float).reshape(3),
                        np.asarray(qb.normal(x), dtype=float).reshape(3)])
        x = x - jac.T @ np.linalg.solve(jac @ jac.T, f)
    return x


def _edge_tangent(qa: Quadric, qb: Quadric, x: np.ndarray, like: np.ndarray) -> np.ndarray:
    t = np.cross(np.asarray(qa.normal(x), dtype=float).reshape(3), np.asarray(qb.normal(x), dtype=float).reshape(3))
    norm = float(np.linalg.norm(t))
    if norm <= 1e-9:
        raise BadInputError("two faces of the corner are tangent along their edge: no edge direction to "
                            "measure the edge length along")
    t = t / norm
    return t if float(t @ like) >= 0 else -t


def _arc_step(chord: np.ndarray, t0: np.ndarray, t1: np.ndarray) -> float:
    """Arc length of a short curve piece from its chord and end tangents: the circular arc with the
    same turning angle theta, ``|chord| (theta/2) / sin(theta/2)`` (exact on circles and lines)."""
    half = 0.5 * math.atan2(float(np.linalg.norm(np.cross(t0, t1))), float(t0 @ t1))
    c = float(np.linalg.norm(chord))
    return c if half <= 1e-8 else c * half / math.sin(half)


def _arc_to_feet(qa: Quadric, qb: Quadric, vertex: np.ndarray, t0: np.ndarray, pts: np.ndarray,
                 scale: float) -> np.ndarray:
    """Arc length along the edge (the intersection curve of qa and qb) from ``vertex`` in direction
    ``t0`` to the foot of each point: the edge point X whose normal plane passes through it,
    ``(P - X).T(X) = 0``.  Two planes: ``(P - V).t0`` exactly.  Otherwise the edge is traced by steps
    of 1/64 of the farthest point's distance (tangent predictor, Newton corrector onto both faces,
    chord lengths) until every point is passed; the largest foot is refined by secant steps on
    ``(P - X(delta)).T(delta)`` from the last trace point before it; a step's arc length is that of
    the circular arc with the step's chord and turning angle (:func:`_arc_step`).  Points behind the vertex get
    their (negative) projection on t0."""
    base = (pts - vertex) @ t0
    if isinstance(qa, Plane) and isinstance(qb, Plane):
        return base
    out = base.copy()
    todo = base > 0
    if not np.any(todo):
        return out
    reach = float(np.max(np.linalg.norm(pts - vertex, axis=1)))
    h = reach / 64.0
    x, tan, s = vertex.copy(), t0.copy(), 0.0
    g_prev = (pts - x) @ tan
    start = np.zeros(len(pts), dtype=int)
    trace = [(x, tan, s)]
    while np.any(todo) and s <= 4.0 * reach + h:
        x_new = _on_both(qa, qb, x + h * tan, scale)
        tan_new = _edge_tangent(qa, qb, x_new, tan)
        s_new = s + _arc_step(x_new - x, tan, tan_new)
        g = (pts - x_new) @ tan_new
        hit = todo & (g <= 0)
        out[hit] = s + (s_new - s) * g_prev[hit] / (g_prev[hit] - g[hit])
        start[hit] = len(trace) - 1
        todo &= ~hit
        x, tan, s, g_prev = x_new, tan_new, s_new, g
        trace.append((x, tan, s))
    out[todo] = s   # not reached within 4x the farthest distance (a closed or turning edge): at least this
    k = int(np.argmax(out))
    if out[k] > 0 and not todo[k]:
        x0, tan0, s0 = trace[start[k]]
        p = pts[k]

        def g_of(delta: float) -> tuple[float, np.ndarray]:
            xd = _on_both(qa, qb, x0 + delta * tan0, scale)
            return float((p - xd) @ _edge_tangent(qa, qb, xd, tan0)), xd

        d0, d1 = 0.0, out[k] - s0
        f0, f1 = float((p - x0) @ tan0), g_of(d1)[0]
        for _ in range(30):
            if f1 == f0:
                break
            d2 = d1 - f1 * (d1 - d0) / (f1 - f0)
            d0, f0, d1 = d1, f1, d2
            f1, xd = g_of(d1)
            if abs(d1 - d0) <= 1e-15 * scale:
                break
        xk = g_of(d1)[1]
        out[k] = s0 + _arc_step(xk - x0, tan0, _edge_tangent(qa, qb, xk, tan0))
    return out


def corner_edge_needs(corner: CornerBlend, samples: int = 41) -> tuple[float, ...]:
    """How much of each edge the corner uses: for edge k (between faces k and k + 1) the largest
    arc length along the edge, from the vertex (the common point of all faces, Newton from the
    vertex ball's centre), to the feet (:func:`_arc_to_feet`) of the corner's points on face k or
    k + 1: the ends of every edge blend's cut arc (where it stops being part of the corner and its
    ball centre sits at the setback) and ``samples`` points along every contact of a corner face
    (sphere, torus, transition) with a face.  The edge's direction is the one towards the kept edge
    blend k.  A sphere corner of three perpendicular planes needs r along each edge; a spherical
    corner ``R + setback`` along an edge with r != R, and on a face the largest contact width of the
    blends and transitions on it."""
    qs = corner.quadrics
    n = len(qs)
    centre, R = corner.vertex_ball
    vertex = corner_point(qs, [1] * n, 0.0, near=centre)
    scale = _scale(qs, [R])
    pts = []
    faces = corner.faces
    for bd in corner.boundaries:
        surf = faces[bd.face].surface
        if bd.face < n and bd.target[0] == "face":          # an edge blend's cut arc: its two ends
            u, v = _side_params(surf, bd.side, 2)
        elif bd.face >= n and bd.target[0] == "quadric":     # a corner face's contact with a face
            u, v = _side_params(surf, bd.side, samples)
        else:
            continue
        pts.append(surf.evaluate(u, v))
    pts = np.concatenate(pts)
    needs = []
    for k in range(n):
        qa, qb = qs[k], qs[(k + 1) % n]
        on = ((np.abs(np.asarray(qa.signed_distance(pts), dtype=float)) <= 1e-7 * scale)
              | (np.abs(np.asarray(qb.signed_distance(pts), dtype=float)) <= 1e-7 * scale))
        mine = pts[on]
        ef = corner.edge_faces[k].surface
        (a, b), (c, d) = ef.domain
        kept = ef.evaluate(np.array([0.5 * (a + b)]), np.array([0.5 * (c + d)]))[0]
        like = kept - vertex
        t0 = _edge_tangent(qa, qb, vertex, like)
        needs.append(float(np.max(_arc_to_feet(qa, qb, vertex, t0, mine, scale), initial=0.0)))
    return tuple(needs)


def _require_edge_lengths(built: CornerBlend, lengths, qs, rs, sides, sb, vertex_radius, given_length, p, tol):
    """RadiusTooLargeError when an edge is shorter than the corner needs on it
    (:func:`corner_edge_needs`), with the largest t such that the radii t * radii fit: t = min_k
    L_k / need_k where the construction is similar in t about the vertex (planes, default setback and
    vertex ball: every length scales with the radii), else by safeguarded secant steps on the same test
    (the corner built at t * radii and its needs compared; bisection where it does not build) to a
    relative 1e-7, t on the side that fits."""
    needs = corner_edge_needs(built)
    bad = [k for k in range(len(qs)) if needs[k] > lengths[k]]
    if not bad:
        return
    similar = all(isinstance(q, Plane) for q in qs) and sb is None and vertex_radius is None
    n = len(qs)

    def excess(t: float) -> float:
        """max_k need_k(t) / L_k - 1 at radii t * radii (<= 0: fits; inf: no corner at all)."""
        trs = tuple(t * r for r in rs)
        length = 2.0 * max(trs) if given_length is None else float(given_length)
        try:
            _check_radius_limits(qs, trs, sides)
            e, c, b, ball, _, m = _construct(qs, trs, sides, sb, vertex_radius, length, p, tol)
            cb = CornerBlend(tuple(e), tuple(c), tuple(b), qs, Certificate(tol, 0.0, 0.0, 0, "pending", exact=True),
                             0.0, 0.0, 1.0, m, ball)
            ns = corner_edge_needs(cb)
        except (BadInputError, RadiusTooLargeError, NoContactError, UnsupportedError):
            return math.inf
        return max(ns[k] / lengths[k] - 1.0 for k in range(n))

    t_lin = min(lengths[k] / needs[k] for k in range(n) if needs[k] > 0)
    if similar:
        t = t_lin * (1.0 - 1e-12)   # so that the reported radii themselves pass the test despite rounding
    else:
        # secant steps on the excess (nearly linear in t) kept inside the bracket, each estimate followed
        # by a probe 1e-7 to the other side so the bracket closes from both ends; midpoints where a
        # corner fails to build
        hi, f_hi = 1.0, max(needs[k] / lengths[k] - 1.0 for k in range(n))
        lo, f_lo = t_lin, excess(t_lin)
        last = [(hi, f_hi), (lo, f_lo)]
        while f_lo > 0:
            hi, f_hi = lo, f_lo
            if lo < 1e-9:
                lo, f_lo = 0.0, -1.0
                break
            lo, f_lo = 0.5 * lo, excess(0.5 * lo)
            last.append((lo, f_lo))
        rel = 1e-7
        for _ in range(40):
            if hi - lo <= 4 * rel * hi:
                break
            (t1, f1), (t2, f2) = last[-2:]
            est = t2 - f2 * (t2 - t1) / (f2 - f1) if math.isfinite(f1 + f2) and f1 != f2 else math.nan
            if not lo + rel * hi <= est <= hi - rel * hi:
                est = 0.5 * (lo + hi)
            f = excess(est)
            last.append((est, f))
            if f <= 0:
                lo, f_lo = est, f
                probe = min(est * (1 + rel), 0.5 * (est + hi))
            else:
                hi, f_hi = est, f
                probe = max(est * (1 - rel), 0.5 * (est + lo))
            if abs(f) <= 10 * rel:
                f = excess(probe)
                if f <= 0:
                    lo, f_lo = max(lo, probe), f
                else:
                    hi, f_hi = min(hi, probe), f
        t = lo
    limit = tuple(t * r for r in rs)
    what = ", ".join(f"edge {k} (between surfaces {k} and {(k + 1) % n}, radius {rs[k]:g}) has length "
                     f"{lengths[k]:.12g} and the corner needs {needs[k]:.12g} of it" for k in bad)
    if max(rs) - min(rs) <= 1e-12 * max(rs):
        fit = f"the largest radius that fits is {limit[0]:.12g}"
    else:
        fit = ("the largest radii that fit in the same proportions are ("
               + ", ".join(f"{r:.12g}" for r in limit) + f"), {t:.12g} times the given ones")
    exc = RadiusTooLargeError(f"the radii {list(rs)} do not fit the edges: {what}; {fit}", limit=max(limit))
    exc.radii_limit = limit
    exc.scale_limit = t
    exc.edge_needs = needs
    raise exc


# --------------------------------------------------------------------------- entry point


def corner_blend(quadrics: Sequence[Quadric], radii: Sequence[float], ball_side: Sequence[int],
                 setback: float | None = None, near: Any = None, tolerance: float = DEFAULT_TOLERANCE, *,
                 vertex_radius: float | None = None, length: float | None = None,
                 samples: int = 41, edge_lengths: Sequence[float | None] | None = None) -> CornerBlend:
    """The edge blends at the vertex of three (or more) quadric faces, trimmed, and the corner faces
    that close them (module docstring: sphere, torus or spherical corner).

    ``quadrics``: three faces (or N > 3 in order around the vertex), ``radii`` one per edge k
    between faces k and k + 1 (mod N), ``ball_side`` one per face.
    ``setback`` (spherical corner): how far beyond the vertex ball each edge blend ends before its
    transition to the vertex ball begins: on planes along the edge from the plane through the vertex
    ball's centre normal to the edge, on curved faces as arc length along the edge blend's spine
    from its point nearest that centre (default ``max(3 |r - R|, R)``, doubled up to twice where
    the transition would fold or cut a face); giving it selects the spherical corner also for equal
    radii (then with ``vertex_radius`` or ``1.5 r``).  ``vertex_radius`` R: the vertex ball
    (default the median radius).  ``length``: how far the edge blends are kept beyond the cut
    (default 2 max(radii)).  ``near``: start of the vertex search on curved faces.
    ``edge_lengths`` (module docstring, *Edge lengths*): one per edge k, the length of the solid's
    edge between faces k and k + 1 from the vertex to its other end (None or inf: unbounded; the
    default None: all unbounded).  RadiusTooLargeError when the corner uses more of an edge than it
    has (:func:`corner_edge_needs`), with the largest radii that fit in the same proportions.  The
    kept edge blends (``length``) are not clipped to the edge lengths.
    The certificate is exact (bound 0) with ``measured`` = the largest boundary gap, except for
    spherical corners on curved faces, whose transitions are fitted (bound = their measured fit
    deviation, :func:`curved_transition`); it also requires ``g1_max_deg <= 0.01`` and no fold
    (ToleranceUnreachableError otherwise).
    """
    from .errors import ToleranceUnreachableError

    qs, rs, sides, sb, p, tol = _check(quadrics, radii, ball_side, setback, near, tolerance)
    if vertex_radius is not None:
        vertex_radius = _finite_number(vertex_radius, "vertex_radius")
        if vertex_radius <= 0:
            raise BadInputError(f"vertex_radius must be positive, got {vertex_radius!r}")
    given_length = length
    length = 2.0 * max(rs) if length is None else _finite_number(length, "length")
    if length <= 0:
        raise BadInputError(f"length must be positive, got {length!r}")
    lengths = _check_edge_lengths_input(edge_lengths, len(qs))
    _check_radius_limits(qs, rs, sides)
    edges, corner, bnds, ball, fit, method = _construct(qs, rs, sides, sb, vertex_radius, length, p, tol)
    provisional = CornerBlend(tuple(edges), tuple(corner), tuple(bnds), qs,
                              Certificate(tol, 0.0, 0.0, 0, "pending", exact=True), 0.0, 0.0, 1.0, method, ball)
    if lengths is not None:
        _require_edge_lengths(provisional, lengths, qs, rs, sides, sb, vertex_radius, given_length, p, tol)
    gap, g1, _ = measure_corner(provisional, samples)
    fold = min(fold_measure(f.surface) for f in corner)
    nsamples = len(bnds) * samples
    exact = all(f.exact for f in corner)
    measured = f"measured: boundary gaps by projection at {samples} points per shared boundary, " \
               f"largest tangent-plane jump {g1:.3g} degrees"
    if exact:
        cert = Certificate(tol, 0.0, gap, nsamples, f"exact {method} corner (every face an exact rational patch, "
                           f"G1 by construction); {measured}", exact=True)
    else:
        cert = Certificate(tol, fit[0], gap, nsamples + fit[1],
                           f"{method} corner with fitted transitions on curved faces: bound = largest deviation of "
                           f"the quintic fits from the exact sections at {fit[1]} midpoint samples (a-posteriori, "
                           f"not proven); the sphere patches and edge blends are exact; {measured}")
    if g1 > G1_GOAL_DEG or fold <= 0 or gap > tol:
        raise ToleranceUnreachableError(
            f"the {method} corner measures gap {gap:.3g}, tangent-plane jump {g1:.3g} degrees, fold measure "
            f"{fold:.3g} (goals: gap <= {tol:g}, jump <= {G1_GOAL_DEG} degrees, fold measure > 0)", limit=gap)
    cert.require()
    return CornerBlend(tuple(edges), tuple(corner), tuple(bnds), qs, cert, g1, gap, fold, method, ball)


def _construct(qs, rs, sides, sb, vertex_radius, length, p, tol):
    """The faces and boundaries of the corner by the construction the radii select (module
    docstring), unmeasured: (edges, corner faces, boundaries, vertex ball, fit, method)."""
    equal = max(rs) - min(rs) <= 1e-12 * max(rs)
    torus = None if equal or sb is not None or len(qs) != 3 else _torus_case(qs, rs, sides)
    fit = (0.0, 0)
    if equal and sb is None:
        edges, corner, bnds, ball = _sphere_corner(qs, rs, sides, p, length)
        method = "sphere"
    elif torus is not None:
        edges, corner, bnds, ball = _torus_corner(qs, rs, sides, torus, length)
        method = "torus"
    else:
        vr = vertex_radius if vertex_radius is not None else (1.5 * rs[0] if equal else None)
        edges, corner, bnds, ball, fit = _spherical_corner(qs, rs, sides, sb, vr, length, p, tol)
        method = "spherical"
    return edges, corner, bnds, ball, fit, method
