"""Checks of a shape read from STEP or BREP (``blendspline check``): validity, solids, free edges,
edge tolerance, face types, volume, and the envelope error of its rolling-ball blend faces.

Written once against the backend protocol (:mod:`freecad_blendspline.backends`); :func:`check_shape`
and :func:`check_file` return a :class:`ShapeCheck` (tests and the demo read its numbers,
:meth:`ShapeCheck.lines` is what the command prints).

Blend faces.  A face is a rolling-ball blend *candidate* when it is a torus, a cylinder or a B-spline
face that meets faces of two different natural quadrics (plane, cylinder, cone, sphere, torus)
tangentially along boundary edges: along the shared edge the face's outward normal (OCC's
``BRepGProp_Face`` at the feet of the edge points, ``Backend.face_normals``) and the neighbour's (the
exact normal of its quadric, turned as the neighbour face) differ by at most :data:`TANGENT_DEG`.
For a candidate with neighbouring quadrics ``q1, q2`` (the kernel's exact quadrics of the neighbour
faces):

* samples: the points ``p`` of the face with its outward unit normal ``n`` (``Backend.face_samples``:
  a ``samples`` x ``samples`` grid over the face's parameter bounds, nodes in the face only, without
  the nodes of a collapsed iso-curve, whose normal is rounding noise);
* ball radius ``R``: a torus's minor radius, a cylinder's radius; for a B-spline face the median of
  the per-sample radii ``r(p)``, each the root of ``|d_k(p + s r n)| = r`` (the ball on side ``s`` of
  the face touches ``q_k``), ``d_k`` the kernel's exact signed distance to ``q_k`` and ``k`` the
  neighbour farther from ``p`` (near its contact with ``q_1`` every r solves the ``q_1`` equation,
  so there the ``q_2`` one is used).  ``g(r) = |d_k(p + s r n)| - r`` is non-increasing (``d_k`` is
  1-Lipschitz) and ``g(0) >= 0``, so the root is found by bisection; samples where ``|g'| < 0.1``
  at the root (r undetermined: the ball's contacts antipodal, a collapsed section) are left out.
  The radius spread ``max |r(p) - R|`` tells how constant the radius is (rounding for exact blends);
* envelope error: ``max over samples and k of | |d_k(p + s R n)| - R |`` (JOBS.md ``blend``, as
  :func:`kernel.envelope.envelope_error`); the side ``s`` (+1: the ball is outside the material, a
  concave edge; -1 inside, a convex edge) is the one with the smaller error;
* G1 jump: the largest angle (degrees) between the face's and the neighbour's outward normals at
  ``4 samples`` points of each contact edge with ``q1`` and ``q2``, its ends included (OCC's fillets
  are often farthest from G1 in a narrow stretch next to a seam).

All are maxima over samples: lower bounds of the true maxima, converging as ``samples`` grows (OCC's
errors oscillate between knots; at 40, the default, within ~15% of a 100 x 100 grid on the tested
fillets).  When a candidate touches more than two quadric surfaces (a fillet ending tangentially on
sphere corners touches four), the pair with the smallest envelope error is its pair (the other
contacts are its end sections).  A candidate whose best envelope error or radius spread exceeds
:data:`NOT_A_BLEND` times its radius is not a rolling-ball blend of its neighbours (e.g. a cylinder
boss between two torus fillets): it is listed in ``ShapeCheck.other_tangent_faces``, not among the
blends.
"""

from __future__ import annotations

import collections
import math
import os
from dataclasses import dataclass, field
from typing import Any, Sequence

import numpy as np

from kernel.errors import BlendSplineError

from .backends import get_backend
from .progress import track

__all__ = ["TANGENT_DEG", "NOT_A_BLEND", "QUADRIC_SURFACES", "BLEND_SURFACES", "BlendFaceCheck",
           "ShapeCheck", "check_shape", "check_file", "read_shape"]

TANGENT_DEG = 5.0
"""Largest angle (degrees) between the outward normals of two faces along their common edge for the
faces to count as tangent there: generous, so that a fillet that misses G1 (OCC's equal-tee fillet
has a face 1.1 degrees off) is still measured and its jump reported; a sharp edge is tens."""

NOT_A_BLEND = 0.1
"""A candidate whose envelope error or radius spread exceeds this fraction of its radius is not a
rolling-ball blend of its two neighbours."""

QUADRIC_SURFACES = ("plane", "cylinder", "cone", "sphere", "torus")
BLEND_SURFACES = ("torus", "cylinder", "bspline")

_SAME_SURFACE = 1e-7  # relative to the model size: the feet of a contact edge on another face's quadric
_MIN_SLOPE = 0.1  # |g'(r)| below which a per-sample radius is not determined
_BISECTIONS = 64  # from [0, 1e3 x model size] down to ~1e-16 of it


@dataclass(frozen=True)
class BlendFaceCheck:
    """The measurements of one blend face (indices are positions in ``Backend.faces(shape)``)."""

    face: int
    surface: str  # "torus", "cylinder" or "bspline"
    radius: float  # R: the torus's minor radius, the cylinder's radius, the median per-sample radius
    radius_spread: float  # max |r(p) - R| over the samples where r(p) was found
    ball_side: int  # +1: the ball is on the outward side of the face (concave edge), -1 inside (convex)
    neighbours: tuple[int, int]  # faces of the two quadrics the ball touches (one face of each)
    neighbour_surfaces: tuple[str, str]
    envelope_error: float  # max over samples and both neighbours of | |d_k(p + s R n)| - R |
    envelope_error_per_neighbour: tuple[float, float]
    g1_jump_deg: float  # largest normal angle along the contact edges with the two neighbours
    samples: int  # face samples used for the envelope error
    contact_samples: int  # edge points used for the G1 jump

    def line(self) -> str:
        side = "ball outside" if self.ball_side > 0 else "ball inside"
        (a, b), (ka, kb) = self.neighbours, self.neighbour_surfaces
        ea, eb = self.envelope_error_per_neighbour
        return (f"face {self.face} {self.surface} r = {self.radius:.9g}: envelope error {self.envelope_error:.2g} "
                f"({ka} face {a}: {ea:.2g}, {kb} face {b}: {eb:.2g}), radius spread {self.radius_spread:.2g}, "
                f"G1 jump {self.g1_jump_deg:.2g} deg, {side}, {self.samples} samples")


@dataclass(frozen=True)
class ShapeCheck:
    """What ``blendspline check`` measures on a shape."""

    path: str | None
    backend: str
    valid: bool  # BRepCheck_Analyzer
    solids: int
    free_edges: int
    max_tolerance: float  # the largest edge tolerance
    face_kinds: dict[str, int]
    volume: float | None  # when the shape is one closed solid
    blends: tuple[BlendFaceCheck, ...] = ()
    other_tangent_faces: tuple[BlendFaceCheck, ...] = field(default=())  # candidates that are no blend

    @property
    def ok(self) -> bool:
        """One valid closed solid (the command's exit code 0)."""
        return self.valid and self.solids == 1 and self.free_edges == 0

    @property
    def worst_envelope_error(self) -> float | None:
        return max((b.envelope_error for b in self.blends), default=None)

    @property
    def worst_g1_jump_deg(self) -> float | None:
        return max((b.g1_jump_deg for b in self.blends), default=None)

    def lines(self) -> list[str]:
        """The command's output, one string per line."""
        out = [f"{self.path or 'shape'}: {'valid' if self.valid else 'INVALID'} (BRepCheck), {self.solids} solid(s), "
               f"{self.free_edges} free edge(s), largest edge tolerance {self.max_tolerance:.3g}",
               "faces: " + ", ".join(f"{n} {k}" for k, n in sorted(self.face_kinds.items()))]
        if self.volume is not None:
            out.append(f"volume: {self.volume:.12g}")
        out.append(f"blend faces: {len(self.blends)}")
        out += ["  " + b.line() for b in self.blends]
        if self.blends:
            worst_env = max(self.blends, key=lambda b: b.envelope_error)
            worst_g1 = max(self.blends, key=lambda b: b.g1_jump_deg)
            out.append(f"worst: envelope error {worst_env.envelope_error:.2g} (face {worst_env.face}), "
                       f"G1 jump {worst_g1.g1_jump_deg:.2g} deg (face {worst_g1.face})")
        if self.other_tangent_faces:
            out.append("tangent to two quadrics but not a rolling-ball blend of them: "
                       + ", ".join(f"face {b.face} {b.surface}" for b in self.other_tangent_faces))
        return out


# --------------------------------------------------------------------------- entry points


def read_shape(path: str, backend: Any = "ocp") -> Any:
    """The shape in a STEP (.step/.stp) or BREP (.brep/.brp) file."""
    bk = get_backend(backend) if isinstance(backend, str) else backend
    ext = os.path.splitext(path)[1].lower()
    return bk.read_brep(path) if ext in (".brep", ".brp") else bk.read_step(path)


def check_file(path: str, backend: Any = "ocp", samples: int = 40) -> ShapeCheck:
    """:func:`check_shape` of the shape in ``path`` (raises BadInputError/OSError when unreadable)."""
    bk = get_backend(backend) if isinstance(backend, str) else backend
    return check_shape(read_shape(path, bk), bk, samples=samples, path=path)


def check_shape(shape: Any, backend: Any = "ocp", samples: int = 40, path: str | None = None) -> ShapeCheck:
    """Validity, topology counts, face types, volume and the blend faces' measurements of ``shape``
    (a native shape of ``backend``); ``samples`` per parameter direction of each blend face."""
    bk = get_backend(backend) if isinstance(backend, str) else backend
    if isinstance(samples, bool) or not isinstance(samples, int) or samples < 2:
        raise ValueError(f"samples must be a whole number of at least 2, got {samples!r}")
    faces = bk.faces(shape)
    infos = [_face_info(bk, f) for f in faces]
    solids = bk.solid_count(shape)
    lo, hi = bk.bounding_box(shape) if faces else (np.zeros(3), np.zeros(3))
    scale = max(float(np.linalg.norm(hi - lo)), 1e-300)
    blends, others = [], []
    candidates = [i for i, info in enumerate(infos) if info["surface"] in BLEND_SURFACES]
    for i in track(candidates, "checking blend faces"):
        res = _blend_face(bk, shape, faces, infos, i, samples, scale)
        if res is None:
            continue
        fits = res.envelope_error <= NOT_A_BLEND * res.radius and res.radius_spread <= NOT_A_BLEND * res.radius
        (blends if fits else others).append(res)
    free = bk.free_edges(shape)
    return ShapeCheck(path=path, backend=bk.name, valid=bk.is_valid(shape), solids=solids, free_edges=free,
                      max_tolerance=bk.max_tolerance(shape),
                      face_kinds=dict(collections.Counter(info["surface"] for info in infos)),
                      volume=bk.volume(shape) if solids == 1 and free == 0 else None, blends=tuple(blends),
                      other_tangent_faces=tuple(others))


# --------------------------------------------------------------------------- one face


@dataclass
class _Contact:
    """The tangent contacts of a face with one neighbouring quadric surface (one or more faces)."""

    face: int
    surface: str
    quadric: Any
    points: np.ndarray
    angle_deg: float


def _angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle between unit vectors in degrees (atan2 form: accurate near 0)."""
    return np.degrees(np.arctan2(np.linalg.norm(np.cross(a, b), axis=-1), np.sum(a * b, axis=-1)))


def _index(bk: Any, faces: Sequence[Any], face: Any) -> int | None:
    return next((k for k, g in enumerate(faces) if bk.is_same(g, face)), None)


def _face_info(bk: Any, face: Any) -> dict:
    """``Backend.face_info``, or an "unrecognised" record for a surface the kernel has no quadric
    for (a spindle torus: minor radius above the major one)."""
    try:
        return bk.face_info(face)
    except (ValueError, BlendSplineError):
        return {"surface": "unrecognised", "quadric": None, "nurbs": None}


def _max_angle(na: np.ndarray, nb: np.ndarray) -> float:
    """Largest angle (degrees) between matching rows of unit normals; NaN rows (no normal at a
    singular point) are left out; inf when no row has both."""
    with np.errstate(invalid="ignore"):
        angles = _angle_deg(na, nb)
    angles = angles[np.isfinite(angles)]
    return float(np.max(angles)) if angles.size else math.inf


def _contacts(bk: Any, shape: Any, faces: Sequence[Any], infos: Sequence[dict], i: int, scale: float,
              n_edge: int) -> list[_Contact]:
    """The quadric surfaces face ``i`` meets tangentially (within TANGENT_DEG) along its edges,
    grouped by surface; ``n_edge`` points per edge, its ends included (where OCC's approximated
    fillets are often farthest from G1: the seam of a closed fillet)."""
    face = faces[i]
    groups: list[_Contact] = []
    for edge in bk.edges(face):
        coarse = bk.edge_points(edge, 5)
        if float(np.max(np.linalg.norm(coarse - coarse[0], axis=1))) <= 1e-12 * scale:
            continue  # a degenerate edge
        for g in bk.edge_faces(shape, edge):
            if bk.is_same(g, face):
                continue  # a seam
            j = _index(bk, faces, g)
            if j is None or infos[j]["surface"] not in QUADRIC_SURFACES or infos[j]["quadric"] is None:
                continue
            q = infos[j]["quadric"]
            # the neighbour's outward normal: its quadric's exact normal, turned as the face is
            # (one sign, from OCC's normals of the neighbour face at the five coarse points)
            with np.errstate(invalid="ignore"):
                turn = np.nanmedian(np.sum(bk.face_normals(g, coarse) * q.normal(coarse), axis=1))
            if not np.isfinite(turn):
                continue
            sign = 1.0 if turn > 0 else -1.0
            if _max_angle(bk.face_normals(face, coarse), sign * q.normal(coarse)) > TANGENT_DEG:
                continue  # a sharp edge: decided on five points, before the dense sampling
            pts = bk.edge_points(edge, n_edge)
            angle = _max_angle(bk.face_normals(face, pts), sign * q.normal(pts))
            if angle > TANGENT_DEG:
                continue
            for c in groups:
                if c.surface == infos[j]["surface"] and _same_surface(c.quadric, q, pts, scale):
                    c.points = np.vstack([c.points, pts])
                    c.angle_deg = max(c.angle_deg, angle)
                    break
            else:
                groups.append(_Contact(j, infos[j]["surface"], q, pts, angle))
    return groups


def _same_surface(qa: Any, qb: Any, pts: np.ndarray, scale: float) -> bool:
    """Whether ``qb`` is ``qa`` (two faces of one quadric): the feet on ``qb`` of its contact edge's
    points (exactly on ``qb``, wherever the edge is within its tolerance) lie on ``qa`` to rounding,
    with parallel normals."""
    feet, _ = qb.closest_point(pts)
    if np.max(np.abs(qa.signed_distance(feet))) > _SAME_SURFACE * scale:
        return False
    return bool(np.all(np.abs(np.sum(qa.normal(feet) * qb.normal(feet), axis=-1)) > 1.0 - 1e-9))


def _radii(p: np.ndarray, n: np.ndarray, s: float, quadrics: Sequence[Any], r_max: float) -> np.ndarray:
    """Per sample, the r > 0 with ``|d_k(p + s r n)| = r`` for the neighbour k farther from p
    (bisection on the non-increasing ``g(r) = |d_k(p + s r n)| - r``); NaN where ``g(r_max) > 0``."""
    far = np.argmax(np.stack([np.abs(q.signed_distance(p)) for q in quadrics]), axis=0)
    out = np.full(len(p), np.nan)
    for k, q in enumerate(quadrics):
        sel = far == k
        if not np.any(sel):
            continue
        pk, nk = p[sel], n[sel]

        def g(r: np.ndarray) -> np.ndarray:
            return np.abs(q.signed_distance(pk + (s * r)[:, None] * nk)) - r

        lo, hi = np.zeros(len(pk)), np.full(len(pk), float(r_max))
        ok = g(hi) <= 0.0
        for _ in range(_BISECTIONS):
            mid = 0.5 * (lo + hi)
            pos = g(mid) > 0.0
            lo, hi = np.where(pos, mid, lo), np.where(pos, hi, mid)
        r = 0.5 * (lo + hi)
        # the root is |g'(r)|^-1 times as uncertain as g: where g is flat (the ball's two contacts
        # antipodal, or p where the sections collapse and p is on both quadrics, r ~ 0) r is not
        # determined and is left out
        h = 1e-4 * r
        slope = (g(r + h) - g(r - h)) / np.where(h > 0.0, 2.0 * h, 1.0)
        out[sel] = np.where(ok & (r > 1e-9 * r_max) & (np.abs(slope) >= _MIN_SLOPE), r, np.nan)
    return out


def _errors(p: np.ndarray, n: np.ndarray, s: float, quadrics: Sequence[Any], radius: float) -> tuple[float, ...]:
    """Per neighbour, the envelope error ``max | |d_k(p + s R n)| - R |``."""
    c = p + (s * radius) * n
    return tuple(float(np.max(np.abs(np.abs(q.signed_distance(c)) - radius))) for q in quadrics)


def _measure(p: np.ndarray, n: np.ndarray, quadrics: Sequence[Any], radius: float | None,
             r_max: float) -> tuple[float, int, tuple[float, ...], np.ndarray | None]:
    """(R, side s, per-neighbour envelope errors, per-sample radii or None) for the side with the
    smaller error; the per-sample radii are solved here only when R is not known (B-spline faces)."""
    best = None
    for s in (-1.0, 1.0):
        r = None
        if radius is None:
            r = _radii(p, n, s, quadrics, r_max)
            good = r[np.isfinite(r)]
            big_r = float(np.median(good)) if good.size else math.nan
        else:
            big_r = float(radius)
        if not math.isfinite(big_r) or big_r <= 0.0:
            continue
        errs = _errors(p, n, s, quadrics, big_r)
        if best is None or max(errs) < max(best[2]):
            best = (big_r, int(s), errs, r)
    return best if best is not None else (math.nan, -1, (math.inf, math.inf), None)


def _blend_face(bk: Any, shape: Any, faces: Sequence[Any], infos: Sequence[dict], i: int, samples: int,
                scale: float) -> BlendFaceCheck | None:
    contacts = _contacts(bk, shape, faces, infos, i, scale, 4 * samples)
    if len(contacts) < 2:
        return None
    info = infos[i]
    radius = None
    if info["surface"] == "torus":
        radius = float(info["quadric"].minor_radius)
    elif info["surface"] == "cylinder":
        radius = float(info["quadric"].radius)
    p, n = bk.face_samples(faces[i], samples)
    if len(p) == 0:
        return None
    r_max = 1e3 * scale
    best = None
    for a in range(len(contacts)):
        for b in range(a + 1, len(contacts)):
            pair = (contacts[a], contacts[b])
            m = _measure(p, n, [c.quadric for c in pair], radius, r_max)
            if best is None or max(m[2]) < max(best[1][2]):
                best = (pair, m)
    (ca, cb), (big_r, side, errs, r) = best
    if r is None and math.isfinite(big_r):
        r = _radii(p, n, float(side), [ca.quadric, cb.quadric], r_max)
    good = r[np.isfinite(r)] if r is not None else np.empty(0)
    spread = float(np.max(np.abs(good - big_r))) if good.size else math.inf
    return BlendFaceCheck(face=i, surface=info["surface"], radius=big_r, radius_spread=spread, ball_side=side,
                          neighbours=(ca.face, cb.face), neighbour_surfaces=(ca.surface, cb.surface),
                          envelope_error=max(errs), envelope_error_per_neighbour=errs,
                          g1_jump_deg=max(ca.angle_deg, cb.angle_deg), samples=int(len(p)),
                          contact_samples=int(len(ca.points) + len(cb.points)))
