"""The demo's part and its blends, declared (issue 9 item 3): what ``make demo`` builds and blends.

The part is one solid made with OCC (``BRepPrimAPI`` primitives fused by ``BRepAlgoAPI_Fuse``,
``ShapeUpgrade_UnifySameDomain``): a plate box 100 x 70 x 10 (z = 0 .. 10) carrying

* a cylinder boss (R 8, top at z 22), a cone frustum (R 9 at the plate to R 4 at z 22) and a
  sphere cap (sphere R 10 centred 4 below the plate top, so it meets the plate at an angle);
* a pipe tee: a vertical post (R 5, top at z 40) with a horizontal branch (R 3, axis at z 28,
  along -x, ending in a flat disc at x 60): the README's R5 x R3 pipe tee;
* box edges of the plate's top face and its vertical edges, with sphere corners where three equal
  radii meet (front corners, radius 2), a (1, 2, 3) corner (back left: radii 6, 2, 4 on its back,
  left and vertical edges) and a (1, 1, 3) corner (back right: radii 6, 2, 2).

:data:`GROUPS` lists the blends as groups, in the order they are blended; groups with the same
``call`` are blended by one :func:`freecad_blendspline.solid.blend_solid` call (the edges of a box
corner must be blended together).  :data:`PENDING` names the groups that need work not merged yet
(fitted closed blends, unequal-radius corners): they are built into the part but not blended, and
the report lists them as pending.  Emptying ``PENDING`` is all it takes to blend them.

Every feature keeps clear of the others (the blends' contact curves stay on their faces): the
feet's contact circles on the plate (radius 7 for the post to 10.4 for the cone and the cap) are
more than 9 apart and more than 3.5 from the box edges' contact lines; the branch (z 25 .. 31,
y 39 .. 45) touches nothing but its post.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

__all__ = ["PLATE", "Edge", "Corner", "Group", "GROUPS", "PENDING", "TOLERANCE", "build_part",
           "active_groups", "pending_groups", "calls", "TEE"]

TOLERANCE = 1e-6  # the envelope tolerance every blend must meet (JOBS.md default)

PLATE = (100.0, 70.0, 10.0)  # length (x), width (y), thickness (z); the plate is [0, L] x [0, W] x [0, T]
_L, _W, _T = PLATE
BOSS = {"center": (20.0, 18.0), "radius": 8.0, "top": 22.0}
CONE = {"center": (20.0, 50.0), "radius": 9.0, "top_radius": 4.0, "top": 22.0}
CAP = {"center": (50.0, 22.0), "radius": 10.0, "depth": 4.0}   # sphere centre 4 below the plate top
TEE = {"post": (78.0, 42.0), "post_radius": 5.0, "post_top": 40.0,
       "branch_z": 28.0, "branch_radius": 3.0, "branch_end": 60.0}   # the branch runs along -x


@dataclass(frozen=True)
class Edge:
    """One edge to blend: a point on it (``near``, found as the edge passing nearest) and its radius."""

    label: str
    near: tuple[float, float, float]
    radius: float
    expect: str   # what the blend is: "exact torus", "exact cylinder", "fitted pipe", ...


@dataclass(frozen=True)
class Corner:
    """A vertex where three blended edges meet (their labels), and what closes it."""

    label: str
    vertex: tuple[float, float, float]
    edges: tuple[str, str, str]
    expect: str   # "sphere corner", "(1, 2, 3) corner", ...


@dataclass(frozen=True)
class Group:
    """Blends shown together: edges (and their corners), blended in the call ``call``."""

    name: str
    feature: str
    edges: tuple[Edge, ...]
    corners: tuple[Corner, ...] = field(default=())
    call: str = ""

    @property
    def call_name(self) -> str:
        return self.call or self.name


def _on_circle(center: tuple[float, float], radius: float, z: float) -> tuple[float, float, float]:
    # at angle pi: off the seams of OCC's cylinders, cones and spheres about z (at angle 0)
    return (center[0] - radius, center[1], z)


def _cone_radius_at(z: float) -> float:
    slope = (CONE["radius"] - CONE["top_radius"]) / (CONE["top"] - _T)
    return CONE["radius"] + slope * (_T - z)


_CAP_FOOT = math.sqrt(CAP["radius"] ** 2 - CAP["depth"] ** 2)   # the cap meets the plate in this circle
_BX, _BY = TEE["post"]

GROUPS: tuple[Group, ...] = (
    Group("equal box corners", "plate: front and side top edges, front vertical edges, two sphere corners", (
        Edge("front top edge", (_L / 2, 0.0, _T), 2.0, "exact cylinder"),
        Edge("left top edge", (0.0, _W / 2, _T), 2.0, "exact cylinder"),
        Edge("right top edge", (_L, _W / 2, _T), 2.0, "exact cylinder"),
        Edge("front left vertical edge", (0.0, 0.0, _T / 2), 2.0, "exact cylinder"),
        Edge("front right vertical edge", (_L, 0.0, _T / 2), 2.0, "exact cylinder")),
        (Corner("front left corner", (0.0, 0.0, _T),
                ("front top edge", "left top edge", "front left vertical edge"), "sphere corner"),
         Corner("front right corner", (_L, 0.0, _T),
                ("front top edge", "right top edge", "front right vertical edge"), "sphere corner")),
        call="box"),
    Group("unequal box corners", "plate: back top edge and back vertical edges, corners (1, 2, 3) and (1, 1, 3)", (
        Edge("back top edge", (_L / 2, _W, _T), 6.0, "exact cylinder"),
        Edge("back left vertical edge", (0.0, _W, _T / 2), 4.0, "exact cylinder"),
        Edge("back right vertical edge", (_L, _W, _T / 2), 2.0, "exact cylinder")),
        (Corner("back left corner (1, 2, 3)", (0.0, _W, _T),
                ("back top edge", "left top edge", "back left vertical edge"), "(1, 2, 3) corner"),
         Corner("back right corner (1, 1, 3)", (_L, _W, _T),
                ("back top edge", "right top edge", "back right vertical edge"), "(1, 1, 3) torus corner")),
        call="box"),
    Group("boss foot", "cylinder boss R 8 on the plate: concave foot", (
        Edge("boss foot", _on_circle(BOSS["center"], BOSS["radius"], _T), 2.0, "exact torus"),)),
    Group("boss rim", "cylinder boss: convex top rim", (
        Edge("boss rim", _on_circle(BOSS["center"], BOSS["radius"], BOSS["top"]), 1.5, "exact torus"),)),
    Group("cone foot", "cone frustum R 9 .. 4 on the plate: concave foot", (
        Edge("cone foot", _on_circle(CONE["center"], CONE["radius"], _T), 2.0, "exact torus"),)),
    Group("cone rim", "cone frustum: convex top rim", (
        Edge("cone rim", _on_circle(CONE["center"], CONE["top_radius"], CONE["top"]), 1.0, "exact torus"),)),
    Group("sphere cap foot", "sphere cap R 10 on the plate: concave foot", (
        Edge("sphere cap foot", _on_circle(CAP["center"], _CAP_FOOT, _T), 2.0, "exact torus"),)),
    Group("post foot", "pipe tee: the post R 5 on the plate, concave foot", (
        Edge("post foot", _on_circle(TEE["post"], TEE["post_radius"], _T), 2.0, "exact torus"),)),
    Group("post rim", "pipe tee: the post's convex top rim", (
        Edge("post rim", _on_circle(TEE["post"], TEE["post_radius"], TEE["post_top"]), 1.0, "exact torus"),)),
    Group("branch rim", "pipe tee: the branch's convex end rim", (
        Edge("branch rim", (TEE["branch_end"], _BY, TEE["branch_z"] - TEE["branch_radius"]), 1.0, "exact torus"),)),
    # the near points of the branch are at its bottom: its seam (at angle 0 about x) is on top
    Group("pipe tee", "pipe tee: the R 5 post and the R 3 branch, concave junction", (
        Edge("pipe tee junction", (_BX - TEE["post_radius"], _BY, TEE["branch_z"] - TEE["branch_radius"]), 1.0,
             "fitted pipe"),)),
)

# groups built into the part but not blended yet: they need the fitted closed blends and the
# unequal-radius corners of freecad_blendspline.solid (not merged yet); the lead empties this
PENDING: tuple[str, ...] = ()


def _check_declaration() -> None:
    names = [g.name for g in GROUPS]
    if len(set(names)) != len(names):
        raise ValueError(f"demo groups must have distinct names, got {names}")
    unknown = [p for p in PENDING if p not in names]
    if unknown:
        raise ValueError(f"PENDING names groups that do not exist: {unknown}; the groups are {names}")
    labels = [e.label for g in GROUPS for e in g.edges] + [c.label for g in GROUPS for c in g.corners]
    if len(set(labels)) != len(labels):
        raise ValueError("demo blends must have distinct labels")
    call_of = {e.label: g.call_name for g in GROUPS for e in g.edges}
    for g in GROUPS:
        for c in g.corners:
            # the three edges of a corner are blended by one blend_solid call
            if any(call_of.get(name) != g.call_name for name in c.edges):
                raise ValueError(f"{c.label}: its edges {c.edges} must be declared in groups of the call "
                                 f"{g.call_name!r}")


_check_declaration()


def active_groups(pending: tuple[str, ...] | None = None) -> list[Group]:
    """The groups blended now (those not in ``pending``, default :data:`PENDING`), in order; a
    ValueError when a blended corner needs an edge of a pending group."""
    pending = PENDING if pending is None else pending
    active = [g for g in GROUPS if g.name not in pending]
    blended = {e.label for g in active for e in g.edges}
    for g in active:
        for c in g.corners:
            missing = [name for name in c.edges if name not in blended]
            if missing:
                raise ValueError(f"{c.label} (group {g.name!r}) needs the edges {missing}, which are pending")
    return active


def pending_groups(pending: tuple[str, ...] | None = None) -> list[Group]:
    pending = PENDING if pending is None else pending
    return [g for g in GROUPS if g.name in pending]


def calls(groups: list[Group]) -> list[tuple[str, list[Group]]]:
    """The blend_solid calls for ``groups``: (call name, its groups), in the order of first appearance."""
    out: list[tuple[str, list[Group]]] = []
    for g in groups:
        for name, members in out:
            if name == g.call_name:
                members.append(g)
                break
        else:
            out.append((g.call_name, [g]))
    return out


def build_part():
    """The unblended part: one valid OCP solid (``TopoDS_Shape``), every face a plane, cylinder, cone
    or sphere (a fused boolean of OCC primitives; coplanar and coaxial pieces unified)."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Fuse
    from OCP.BRepPrimAPI import (BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCone, BRepPrimAPI_MakeCylinder,
                                 BRepPrimAPI_MakeSphere)
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt
    from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
    from OCP.TopTools import TopTools_ListOfShape

    def ax(origin, direction=(0.0, 0.0, 1.0)):
        return gp_Ax2(gp_Pnt(*map(float, origin)), gp_Dir(*map(float, direction)))

    sink = _T - 2.0   # the features start inside the plate, so that the fuse makes one solid
    plate = BRepPrimAPI_MakeBox(gp_Pnt(0.0, 0.0, 0.0), _L, _W, _T).Shape()
    boss = BRepPrimAPI_MakeCylinder(ax((*BOSS["center"], sink)), BOSS["radius"], BOSS["top"] - sink).Shape()
    cone = BRepPrimAPI_MakeCone(ax((*CONE["center"], sink)), _cone_radius_at(sink), CONE["top_radius"],
                                CONE["top"] - sink).Shape()
    centre_z = _T - CAP["depth"]
    lowest = math.asin((sink + 1.0 - centre_z) / CAP["radius"])   # cut the sphere inside the plate
    cap = BRepPrimAPI_MakeSphere(ax((*CAP["center"], centre_z)), CAP["radius"], lowest, 0.5 * math.pi).Shape()
    post = BRepPrimAPI_MakeCylinder(ax((*TEE["post"], sink)), TEE["post_radius"], TEE["post_top"] - sink).Shape()
    branch = BRepPrimAPI_MakeCylinder(ax((TEE["branch_end"], _BY, TEE["branch_z"]), (1.0, 0.0, 0.0)),
                                      TEE["branch_radius"], _BX - TEE["branch_end"]).Shape()
    args, tools = TopTools_ListOfShape(), TopTools_ListOfShape()
    args.Append(plate)
    for s in (boss, cone, cap, post, branch):
        tools.Append(s)
    fuse = BRepAlgoAPI_Fuse()
    fuse.SetArguments(args)
    fuse.SetTools(tools)
    fuse.Build()
    if not fuse.IsDone():
        raise RuntimeError("OCC could not fuse the demo part")
    unify = ShapeUpgrade_UnifySameDomain(fuse.Shape(), True, True, True)
    unify.Build()
    return unify.Shape()
