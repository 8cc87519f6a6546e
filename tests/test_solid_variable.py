"""Variable-radius blends of box edges (freecad_blendspline.solid, a ``radius_law`` per edge), the same
cases in both backends: the top front edge (y = 0, z = 6, along x) of a 10 x 8 x 6 box with the radius
going 1 -> 2 and 1 -> 2 -> 1.

References, all independent of the code under test:

* the law: OCC's own ``Law_Interpol`` with zero end slopes (what ``ChFiDS_FilSpine`` builds for
  ``BRepFilletAPI_MakeFillet::Add(UandR, E)`` on a lone edge), evaluated by OCC;
* validity, one solid, free edges, edge tolerances: OCC;
* G1: OCC's normals of the blend face and its neighbours at points of the contact edges (<= 0.01
  degrees); at the end sections the blend meets the cap square (90 degrees);
* envelope error: points and normals of the blend face by OCC (D1); the ball centre ``c = p - r n``
  (inside the material: a convex edge) with r = r(s), s the relative arc length of c's foot on the
  edge (fixed-point iteration: the rolling ball for s has its centre in the edge's normal plane at s);
  distances to the two planes analytic;
* volume: the material removed is, in each plane x = x0 normal to the edge, the square [0, r(x0)]^2 at
  the edge's corner less the union of the sections of the balls (centre (t, r(t), r(t)) in edge
  coordinates, radius r(t)): their discs of radius sqrt(r(t)^2 - (x0 - t)^2), integrated in polar
  coordinates about the disc centre of x0 (the ray's exit from the union: the largest exit over t,
  by a dense grid and golden-section refinement), then over x0 (Gauss-Legendre).  (The normal-section
  value (1 - pi/4) r(x0)^2 is OCC's fillet's, whose sections are circles in the normal planes; a
  rolling ball's envelope is not: the balls of nearby t bulge into the corner by O(r'^2).)
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from freecad_blendspline.backends import get_backend
from freecad_blendspline.solid import blend_solid, radius_law
from kernel.errors import BadInputError, RadiusTooLargeError, UnsupportedError
from tests.test_jobs import run_cli
from tests.test_solid import accurate_volume, assert_sound

BACKENDS = ["ocp", "freecad"]
L, W, H = 10.0, 8.0, 6.0
A_END, B_END = np.array([0.0, 0.0, H]), np.array([L, 0.0, H])   # the top front edge
RAMP = [[0.0, 1.0], [1.0, 2.0]]
BUMP = [[0.0, 1.0], [0.5, 2.0], [1.0, 1.0]]
G1_LIMIT_DEG = 0.01


@pytest.fixture(scope="module", params=BACKENDS)
def backend(request):
    return get_backend(request.param)


def make_box(bk):
    if bk.name == "ocp":
        from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
        return BRepPrimAPI_MakeBox(L, W, H).Shape()
    import Part
    return Part.makeBox(L, W, H)


def occ_law(pairs):
    """r(s) by OCC's Law_Interpol through the pairs with zero slopes at both ends."""
    from OCP.gp import gp_Pnt2d
    from OCP.Law import Law_Interpol
    from OCP.TColgp import TColgp_Array1OfPnt2d

    arr = TColgp_Array1OfPnt2d(1, len(pairs))
    for i, (s, r) in enumerate(pairs):
        arr.SetValue(i + 1, gp_Pnt2d(float(s), float(r)))
    law = Law_Interpol()
    law.Set(arr, 0.0, 0.0, False)
    return np.vectorize(lambda s: law.Value(float(s)))


def spec(pairs, reverse=False):
    """The edge spec: points at s from x = 0 (or from x = L with ``reverse``)."""
    pts = [list(B_END + s * (A_END - B_END)) if reverse else list(A_END + s * (B_END - A_END)) for s, _ in pairs]
    return {"near": [5.0, 0.0, H], "radius_law": pairs, "radius_law_points": pts}


def removed_volume(r_of, n_x=16, n_th=24, splits=(0.0, L)):
    """The volume the rolling-ball blend removes (module docstring), r_of(x) the radius at x."""
    gx, wx = np.polynomial.legendre.leggauss(n_x)
    gt, wt = np.polynomial.legendre.leggauss(n_th)
    golden = (math.sqrt(5.0) - 1.0) / 2.0
    total = 0.0
    for xa, xb in zip(splits[:-1], splits[1:]):
        for xg, wg in zip(xa + (xb - xa) * (gx + 1) / 2, wx * (xb - xa) / 2):
            r0 = float(r_of(xg))
            area = 0.0
            for ta, tb in ((math.pi, 1.25 * math.pi), (1.25 * math.pi, 1.5 * math.pi)):
                th = ta + (tb - ta) * (gt + 1) / 2
                u = np.stack([np.cos(th), np.sin(th)], axis=1)

                def exit_(t):   # exits of ray i from the discs of t[i, j] (t: (n_th, m))
                    r = r_of(t)
                    rho2 = r * r - (xg - t) ** 2
                    b = (u[:, :1] + u[:, 1:]) * (r - r0)          # u . (disc centre - Q), both coordinates r - r0
                    disc = b * b - 2.0 * (r - r0) ** 2 + rho2
                    return np.where(disc >= 0, b + np.sqrt(np.maximum(disc, 0.0)), -np.inf)

                t = np.linspace(max(0.0, xg - 3.0), min(L, xg + 3.0), 601)
                grid = exit_(np.broadcast_to(t, (len(th), len(t))))
                k = np.argmax(grid, axis=1)
                h = t[1] - t[0]
                lo, hi = np.maximum(t[k] - h, t[0]), np.minimum(t[k] + h, t[-1])
                for _ in range(60):
                    x1, x2 = hi - golden * (hi - lo), lo + golden * (hi - lo)
                    f1, f2 = exit_(x1[:, None])[:, 0], exit_(x2[:, None])[:, 0]
                    hi = np.where(f1 > f2, x2, hi)
                    lo = np.where(f1 > f2, lo, x1)
                rho = np.maximum(exit_((0.5 * (lo + hi))[:, None])[:, 0], grid.max(axis=1))
                square = r0 / np.maximum(np.abs(np.cos(th)), np.abs(np.sin(th)))
                area += float(np.sum(wt * (tb - ta) / 2 * 0.5 * (square ** 2 - rho ** 2)))
            total += wg * area
    return total


def test_removed_volume_reference_of_a_constant_radius():
    # a constant radius: every ball's section is inside the one of x0: (1 - pi/4) r^2 L exactly
    got = removed_volume(lambda x: np.full(np.shape(x), 1.5), n_x=4, n_th=24)
    assert got == pytest.approx((1 - math.pi / 4) * 1.5 ** 2 * L, rel=1e-9)


def test_radius_law_is_occs_interpolating_law():
    for pairs in (RAMP, BUMP, [[0.0, 2.0], [0.2, 1.0], [0.7, 3.0], [1.0, 1.5]]):
        s = np.linspace(0.0, 1.0, 501)
        ours = radius_law(pairs).evaluate(s)[:, 0]
        assert np.max(np.abs(ours - occ_law(pairs)(s))) <= 1e-12
    # OCC's smooth step for two pairs: 1 + 3 s^2 - 2 s^3, not a straight ramp
    s = np.linspace(0.0, 1.0, 11)
    assert np.max(np.abs(radius_law(RAMP).evaluate(s)[:, 0] - (1 + 3 * s ** 2 - 2 * s ** 3))) <= 1e-13
    # pairs inside (0, 1): constant before the first and after the last (Law_Constant)
    law = radius_law([[0.25, 1.0], [0.75, 2.0]])
    assert law.evaluate(np.array([0.0, 0.1, 0.9, 1.0]))[:, 0] == pytest.approx([1, 1, 2, 2], abs=1e-14)


def envelope_error(bk, face, r_of, n=(41, 9)):
    """Largest |distance(c, plane) - r(s)| over the ball centres c = p - r(s) n (module docstring)."""
    u0, u1, v0, v1 = bk.face_info(face)["bounds"]
    native = bk.face_surface(face)
    _, su, sv, *_ = bk.surface_derivatives(native, 0.5 * (u0 + u1), 0.5 * (v0 + v1))
    p_mid = bk.evaluate_surface(native, np.array([0.5 * (u0 + u1)]), np.array([0.5 * (v0 + v1)]))[0]
    sign = 1.0 if float(np.cross(su, sv) @ bk.face_normal(face, p_mid)) > 0 else -1.0
    d = (B_END - A_END) / L
    err = 0.0
    for u in np.linspace(u0, u1, n[0]):
        for v in np.linspace(v0, v1, n[1]):
            p, su, sv, *_ = bk.surface_derivatives(native, u, v)
            nrm = sign * np.cross(su, sv) / np.linalg.norm(np.cross(su, sv))
            s = float((p - A_END) @ d) / L
            for _ in range(60):
                c = p - float(r_of(s)) * nrm
                s, s_old = min(1.0, max(0.0, float((c - A_END) @ d) / L)), s
                if abs(s - s_old) <= 1e-15:
                    break
            r = float(r_of(s))
            c = p - r * nrm
            err = max(err, abs((H - c[2]) - r), abs(c[1] - r))   # distances to z = 6 and y = 0
    return err


@pytest.mark.parametrize("pairs, reverse", [(RAMP, False), (RAMP, True), (BUMP, False)],
                         ids=["1 -> 2", "1 -> 2 from the far end", "1 -> 2 -> 1"])
def test_variable_radius_box_edge(backend, tmp_path, pairs, reverse):
    box = make_box(backend)
    result = blend_solid(box, spec(pairs, reverse), None)
    solid = result.shape
    assert_sound(backend, solid)
    (edge,) = result.edges
    assert edge.kind == "fitted" and edge.convex is True and edge.radius_law == tuple(map(tuple, pairs))
    cert = edge.certificate
    assert cert.met and cert.measured <= cert.bound <= 1e-6
    law = occ_law(pairs)
    r_of = (lambda s: law(1.0 - np.asarray(s))) if reverse else law   # s from x = 0
    assert edge.radius == pytest.approx(float(np.max(r_of(np.linspace(0, 1, 2001)))), rel=1e-9)
    blend = [f for f in backend.faces(solid) if backend.face_info(f)["surface"] == "bspline"]
    assert len(blend) == 1 and len(backend.faces(solid)) == 7
    assert envelope_error(backend, blend[0], r_of) <= 1e-6
    # G1 along the contacts; the end sections in the cap planes x = 0 and x = L, square with them
    from tests.test_solid_fitted import edge_points
    contacts, ends = 0, 0
    for e in backend.edges(blend[0]):
        faces = backend.edge_faces(solid, e)
        assert len(faces) == 2
        pts = edge_points(backend, e, 12)
        angles = []
        for p in pts:
            n0, n1 = (backend.face_normal(f, p) for f in faces)
            angles.append(math.degrees(math.atan2(float(np.linalg.norm(np.cross(n0, n1))), float(n0 @ n1))))
        if np.ptp(pts[:, 0]) <= 1e-9:   # an end section
            ends += 1
            assert abs(pts[0, 0]) <= 1e-12 or abs(pts[0, 0] - L) <= 1e-12
            assert max(abs(a - 90.0) for a in angles) <= G1_LIMIT_DEG
        else:
            contacts += 1
            assert max(angles) <= G1_LIMIT_DEG
    assert (contacts, ends) == (2, 2)
    # the volume removed: the union-of-balls reference, and within 1 % of the normal-section estimate
    want = removed_volume(lambda x: r_of(np.asarray(x) / L), splits=(0.0, 0.5 * L, L))
    got = L * W * H - accurate_volume(backend, solid, tmp_path)
    assert got == pytest.approx(want, rel=1e-6)
    from scipy.integrate import quad
    section = quad(lambda x: (1 - math.pi / 4) * float(r_of(x / L)) ** 2, 0.0, L, points=[0.5 * L])[0]
    assert 0.0 < section - got <= 0.03 * section   # the balls of nearby t bulge into the corner
    # the input is unchanged
    assert len(backend.faces(box)) == 6 and accurate_volume(backend, box, tmp_path) == pytest.approx(L * W * H)


def test_bad_radius_laws(backend):
    box = make_box(backend)
    with pytest.raises(BadInputError, match=r"edge \d+.*radius must be positive"):
        blend_solid(box, spec([[0.0, 1.0], [1.0, -0.5]]), None)
    bad = spec(RAMP)
    bad["radius_law_points"] = [[0.0, 0.0, H], [L, 0.5, H]]
    with pytest.raises(BadInputError, match=r"edge \d+.*radius_law_points\[1\].*not on the edge"):
        blend_solid(box, bad, None)
    bad["radius_law_points"] = [[5.0, 0.0, H], [L, 0.0, H]]   # on the edge, at s = 0.5 and 1 for s = 0 and 1
    with pytest.raises(BadInputError, match="from neither end"):
        blend_solid(box, bad, None)
    with pytest.raises(BadInputError, match="needs radius_law_points"):
        blend_solid(box, {"near": [5.0, 0.0, H], "radius_law": RAMP}, None)
    # the front face is H = 6 high: a law up to 7 runs off it; the limit: the law scaled to a largest 6
    with pytest.raises(RadiusTooLargeError, match=r"edge \d+, the line") as info:
        blend_solid(box, spec([[0.0, 5.0], [1.0, 7.0]]), None)
    assert info.value.limit == pytest.approx(H, rel=1e-6)
    # another blended edge at a vertex of the variable one: not handled, naming the edge
    with pytest.raises(UnsupportedError, match=r"edge \d+, the line.*variable radius meets other blended edges"):
        blend_solid(box, [spec(RAMP), {"near": [0.0, 4.0, H]}], [None, 1.0])


def _box_step(tmp_path):
    ocp = get_backend("ocp")
    path = tmp_path / "box.step"
    ocp.write_step(make_box(ocp), str(path))
    return path


def test_job_with_a_radius_law(tmp_path):
    _box_step(tmp_path)
    job = {"format": "blendspline/1", "job": "blend_solid", "tolerance": 1e-6, "input": "box.step",
           "edges": [spec(BUMP)]}
    proc, report, out = run_cli(tmp_path, job)
    assert proc.returncode == 0, json.dumps(report)[:2000]
    (edge,) = report["edges"]
    assert edge["kind"] == "fitted" and not edge["fallback"] and edge["radius_law"] == BUMP
    cert = edge["certificate"]
    assert not cert["exact"] and cert["measured"] <= cert["bound"] <= 1e-6
    assert report["valid"] and report["max_edge_tolerance"] <= 1e-6
    ocp = get_backend("ocp")
    back = ocp.read_step(str(out))
    assert ocp.is_valid(back) and ocp.free_edges(back) == 0
    want = removed_volume(lambda x: occ_law(BUMP)(np.asarray(x) / L), splits=(0.0, 0.5 * L, L))
    assert L * W * H - ocp.volume(back) == pytest.approx(want, rel=1e-6)
