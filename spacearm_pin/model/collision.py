"""Collision geometry of a URDF: Pinocchio's ``GeometryModel`` (coal), the pairs checked, the levers.

The pairs checked are every pair of collision geometries on different bodies, less those
**excluded**, each with its reason: two geometries on one rigid body (a fixed joint merges a
link into its parent), bodies adjacent in the tree (joined by one joint: they touch at the
joint by construction), and bodies that already touch at the zero pose (by construction, as
a link's housing inside its neighbour). A collision-pairs file (SRDF style) overrides both
ways: ``<disable_collisions link1="a" link2="b"/>`` excludes a pair, ``<enable_collisions
link1="a" link2="b"/>`` checks a pair the rules excluded.

Distances are coal's signed distances [m] (negative: the penetration depth, GJK/EPA) between the
geometries (a mesh is taken as its convex hull: 100 times faster than the mesh's own
distance, and conservative, a contact is never missed, one inside a mesh's concavity may be
reported), in the base frame of the fixed-base model; the satellite's free motion moves every
body rigidly, so a contact depends on the joint angles only. Each distance is a function of the
configuration alone, not of the evaluations before it (:func:`stateless_geometry_data`).
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from ..exceptions import UrdfError
from .collision_pairs import read_collision_pairs
from .urdf_file import package_dirs_for


@dataclass(frozen=True)
class ExcludedPair:
    """A pair of bodies not checked, and why (``same body``, ``adjacent``, ``touch at zero``, ``file``)."""

    link_a: str
    link_b: str
    reason: str

    def to_dict(self) -> dict[str, object]:
        """JSON-ready form."""
        return {"links": [self.link_a, self.link_b], "reason": self.reason}


@dataclass
class CollisionModel:
    """A robot's collision geometry with the pairs to check.

    Attributes:
        model: the fixed-base Pinocchio model (joint angles ``q1..qN`` in its order).
        geometry: the collision ``GeometryModel``; its ``collisionPairs`` are the checked pairs.
        pair_links: ``(link_a, link_b)`` of each checked pair, in ``geometry.collisionPairs`` order.
        pair_geometries: the names of the pair's two geometries (the URDF's ``<collision name=>``,
            else Pinocchio's ``LINK_K``).
        excluded: the pairs of bodies not checked, with their reasons.
        levers: shape (pairs, nv): how far [m per rad, or m per m for a prismatic joint] a point of
            either geometry of a pair can move relative to the other per unit of each joint's motion
            (the distance from the joint's axis to the farthest point the joint carries, bounded
            over every configuration by the chain's lengths).
        source: where the exclusions come from (``automatic`` or the collision-pairs file).
    """

    model: pin.Model
    geometry: pin.GeometryModel
    pair_links: list[tuple[str, str]]
    excluded: list[ExcludedPair]
    levers: np.ndarray
    pair_geometries: list[tuple[str, str]] = field(default_factory=list)
    source: str = "automatic"
    data: pin.Data = field(init=False, repr=False)
    geometry_data: pin.GeometryData = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.data = self.model.createData()
        self.geometry_data = stateless_geometry_data(self.geometry)

    @property
    def pair_count(self) -> int:
        """Number of checked pairs."""
        return len(self.pair_links)

    def configuration(self, angles: np.ndarray) -> np.ndarray:
        """Pinocchio's configuration, shape (nq,), from joint angles [rad or m], shape (nv,)."""
        from .batch import configuration_from_angles

        return configuration_from_angles(self.model, np.asarray(angles, dtype=float).reshape(1, -1))[0]

    def distances(self, angles: np.ndarray) -> np.ndarray:
        """Signed distances [m] of the checked pairs at joint angles ``angles``, shape (nv,).

        Returns:
            Shape (pairs,): the clearance of each pair, negative by the penetration depth.
        """
        q = self.configuration(angles)
        pin.computeDistances(self.model, self.data, self.geometry, self.geometry_data, q)
        return np.array([r.min_distance for r in self.geometry_data.distanceResults], dtype=float)

    def pair_distance(self, angles: np.ndarray, pair: int) -> float:
        """Signed distance [m] of checked pair ``pair`` alone at joint angles ``angles``, shape (nv,).

        The same number as ``distances(angles)[pair]``, for half the time on the arm's 8 pairs.
        """
        q = self.configuration(angles)
        pin.updateGeometryPlacements(self.model, self.data, self.geometry, self.geometry_data, q)
        return float(pin.computeDistance(self.geometry, self.geometry_data, pair).min_distance)

    def summary(self) -> dict[str, object]:
        """JSON-ready: the checked pairs, the excluded ones and their reasons, the source."""
        return {
            "checked_pairs": [list(p) for p in self.pair_links],
            "checked_geometries": [list(p) for p in self.pair_geometries],
            "excluded_pairs": [e.to_dict() for e in self.excluded],
            "pairs_source": self.source,
        }


def stateless_geometry_data(geometry: pin.GeometryModel) -> pin.GeometryData:
    """Pinocchio's ``GeometryData`` whose distances depend on the configuration alone.

    Pinocchio asks coal to start each pair's GJK from that pair's previous result; the distance
    found then depends, within coal's tolerance (about 1e-6 m on a penetration depth), on what
    was evaluated before. Without that cache the same configuration gives the same bits whatever
    the order of the evaluations (the sweep's bisection, the blocks of a stream, earlier motions).
    """
    import warnings

    data = pin.GeometryData(geometry)
    with warnings.catch_warnings():  # coal deprecates the flag in favour of gjk_initial_guess, already the default
        warnings.simplefilter("ignore", DeprecationWarning)
        for request in data.distanceRequests:
            request.enable_cached_gjk_guess = False
    return data


def _collision_names(path: Path) -> dict[str, list[str | None]]:
    """Link name -> the ``name`` attribute of each of its ``<collision>`` elements, in order."""
    try:
        root = ET.parse(path).getroot()
    except (OSError, ET.ParseError):
        return {}
    return {str(link.get("name")): [c.get("name") for c in link.findall("collision")] for link in root.iter("link")}


def _convex_hulls(geometry: pin.GeometryModel) -> None:
    """Replace every mesh (coal BVH) by its convex hull, in place."""
    import coal

    for obj in geometry.geometryObjects:
        if isinstance(obj.geometry, coal.BVHModelBase):
            obj.geometry.buildConvexHull(True, "Qt")
            obj.geometry = obj.geometry.convex


def _link_of(model: pin.Model, obj: pin.GeometryObject) -> str:
    return str(model.frames[obj.parentFrame].name)


def _ancestors(model: pin.Model, joint: int) -> list[int]:
    """Joint indices from ``joint`` up to the universe (0), both included."""
    chain = [joint]
    while chain[-1] != 0:
        chain.append(int(model.parents[chain[-1]]))
    return chain


def _is_prismatic(model: pin.Model, joint: int) -> bool:
    return model.joints[joint].shortname().startswith("JointModelP")


def _reach(model: pin.Model, joint: int, below: list[int], obj: pin.GeometryObject) -> float:
    """Farthest a point of ``obj`` can be from ``joint``'s origin [m], over every configuration.

    ``below``: the joints from just below ``joint`` down to the geometry's parent joint.
    """
    geometry = obj.geometry
    geometry.computeLocalAABB()
    length = float(np.linalg.norm(obj.placement.translation + obj.placement.rotation @ geometry.aabb_center))
    length += float(geometry.aabb_radius)
    for k in below:
        length += float(np.linalg.norm(model.jointPlacements[k].translation))
        if _is_prismatic(model, k):
            idx = model.joints[k].idx_q
            travel = max(abs(model.lowerPositionLimit[idx]), abs(model.upperPositionLimit[idx]))
            if not np.isfinite(travel):
                raise UrdfError("", f"prismatic joint {model.names[k]} has no finite range: collisions need one")
            length += float(travel)
    return length


def _pair_levers(model: pin.Model, geometry: pin.GeometryModel, first: int, second: int) -> np.ndarray:
    """Per-joint lever [m/rad, m/m] of a pair: joints above their common ancestor move both alike."""
    objs = geometry.geometryObjects[first], geometry.geometryObjects[second]
    chains = [_ancestors(model, int(o.parentJoint)) for o in objs]
    common = set(chains[0]) & set(chains[1])
    levers = np.zeros(model.nv)
    for obj, chain in zip(objs, chains, strict=True):
        own = [j for j in chain if j not in common]  # from the geometry's joint up, common ancestor excluded
        for position, joint in enumerate(own):
            below = list(reversed(own[:position]))
            reach = 1.0 if _is_prismatic(model, joint) else _reach(model, joint, below, obj)
            levers[model.joints[joint].idx_v] += reach
    return levers


def load_collision_model(
    urdf: str | Path, model: pin.Model, *, pairs_file: str | Path | None = None
) -> CollisionModel | None:
    """The collision model of a URDF, or ``None`` when it has no ``<collision>`` element.

    Args:
        urdf: the URDF file (meshes resolved as for the visuals).
        model: its fixed-base Pinocchio model.
        pairs_file: an SRDF-style file of pairs to disable or enable (see the module's docstring).

    Returns:
        The :class:`CollisionModel`, its pairs chosen by the rules above.

    Raises:
        UrdfError: Pinocchio or coal cannot load the collision geometry.
        CollisionPairsError: a bad collision-pairs file.
    """
    from .robot import native_output_captured

    path = Path(urdf)
    error: Exception | None = None
    with native_output_captured():
        try:
            geometry = pin.buildGeomFromUrdf(
                model, str(path), pin.GeometryType.COLLISION, package_dirs=package_dirs_for(path)
            )
        except (ValueError, RuntimeError) as exc:
            error = exc
    if error is not None:
        raise UrdfError(str(path), f"Pinocchio cannot load its collision geometry: {error}")
    if geometry.ngeoms == 0:
        return None
    _convex_hulls(geometry)
    objs = list(geometry.geometryObjects)
    urdf_names = _collision_names(path)

    def label(obj: pin.GeometryObject) -> str:
        link, _, k = str(obj.name).rpartition("_")
        names = urdf_names.get(link, [])
        given = names[int(k)] if k.isdigit() and int(k) < len(names) else None
        return given or str(obj.name)

    links = {str(f.name) for f in model.frames if f.type == pin.FrameType.BODY}
    disabled, enabled = read_collision_pairs(pairs_file, links) if pairs_file is not None else (set(), set())
    geometry.addAllCollisionPairs()
    data, gdata = model.createData(), pin.GeometryData(geometry)
    pin.computeDistances(model, data, geometry, gdata, pin.neutral(model))
    at_zero = [float(r.min_distance) for r in gdata.distanceResults]
    keep: list[pin.CollisionPair] = []
    pair_links: list[tuple[str, str]] = []
    pair_geometries: list[tuple[str, str]] = []
    excluded: dict[frozenset[str], ExcludedPair] = {}
    for k, pair in enumerate(geometry.collisionPairs):
        a, b = objs[pair.first], objs[pair.second]
        la, lb = _link_of(model, a), _link_of(model, b)
        ja, jb = int(a.parentJoint), int(b.parentJoint)
        key = frozenset((la, lb))
        reason = None
        if ja == jb:
            reason = "same rigid body (joined by fixed joints)" if la != lb else "same link"
        elif model.parents[ja] == jb or model.parents[jb] == ja:
            reason = "adjacent in the tree"
        elif at_zero[k] <= 0.0:
            reason = f"touch at the zero pose (distance {at_zero[k]:.4g} m)"
        if key in disabled:
            reason = f"disabled in {path_name(pairs_file)}"
        elif reason is not None and key in enabled and la != lb:
            reason = None
        if reason is not None:
            if la != lb:
                excluded.setdefault(key, ExcludedPair(la, lb, reason))
            continue
        keep.append(pin.CollisionPair(pair.first, pair.second))
        pair_links.append((la, lb))
        pair_geometries.append((label(a), label(b)))
    geometry.removeAllCollisionPairs()
    for pair in keep:
        geometry.addCollisionPair(pair)
    levers = np.array([_pair_levers(model, geometry, p.first, p.second) for p in keep]).reshape(len(keep), model.nv)
    checked = {frozenset(p) for p in pair_links}
    excluded_list = [e for key, e in excluded.items() if key not in checked]
    return CollisionModel(
        model, geometry, pair_links, excluded_list, levers, pair_geometries,
        source="automatic" if pairs_file is None else f"automatic, then {path_name(pairs_file)}",
    )  # fmt: skip


def path_name(path: str | Path | None) -> str:
    """How a file is named in messages."""
    return "" if path is None else str(path)
