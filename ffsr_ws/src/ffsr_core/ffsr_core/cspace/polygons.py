# SPDX-License-Identifier: Apache-2.0
# Copyright 2026 The ffsr authors
"""
Obstacle polygons in the inertial frame and the planar predicates on them.

A valid obstacle is a simple polygon: at least 3 finite vertices, no two consecutive
vertices equal (do not repeat the first vertex at the end), non-zero area, and no two
edges meeting except consecutive ones at their shared vertex. Either orientation is
accepted; vertices are stored counter-clockwise. Coordinates in m.

Polygons are closed sets: touching an edge or a vertex counts as contact.

Validation is O(k log k) in the vertex count k: the O(k) checks in numpy, simplicity by
GEOS (shapely) noding. Polygons above a vertex limit (``MAX_VERTICES`` by default) are
refused before any of it.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Mapping
from dataclasses import dataclass, field, InitVar
import re

from ffsr_core.geometry import cross2
from ffsr_core.text import plain_repr
import numpy as np
import shapely

# A polygon whose |area| is below this fraction of its bounding box's squared diagonal
# counts as zero-area (its vertices are collinear up to rounding).
ZERO_AREA_FRACTION = 1e-12
# Default per-polygon vertex limit of Polygon and validate_polygons (None: no limit). At
# the limit validation takes about 0.1 s; the limit keeps a node answering in time.
MAX_VERTICES = 5000
# Edges within this fraction of the bounding box's diagonal of GEOS's reported
# self-intersection point are the ones named in the error (GEOS rounds the point).
SELF_INTERSECTION_TOLERANCE = 1e-9


class PolygonError(ValueError):
    """
    An invalid obstacle polygon.

    index: its position in the list given (None for a lone polygon), id: its id if any,
    reason: what is wrong with it.
    """

    def __init__(self, reason: str, index: int | None = None,
                 id: str | None = None):  # noqa: A002
        self.reason, self.index, self.id = reason, index, id
        where = 'polygon' if index is None else f'obstacle {index}'
        if id is not None:
            where += f' (id {id!r})'
        super().__init__(f'{where}: {reason}')


def segments_intersect(a, b, c, d) -> np.ndarray:
    """
    Return True where closed segments [a, b] and [c, d] share a point; all (..., 2), broadcast.

    Touching, collinear overlap and zero-length segments are handled.
    """
    a, b, c, d = (np.asarray(p, dtype=float) for p in (a, b, c, d))
    # Signs, not products: products of tiny orientations could underflow to 0.
    s1, s2 = np.sign(cross2(b - a, c - a)), np.sign(cross2(b - a, d - a))
    s3, s4 = np.sign(cross2(d - c, a - c)), np.sign(cross2(d - c, b - c))
    collinear = (s1 == 0) & (s2 == 0) & (s3 == 0) & (s4 == 0)
    # Collinear segments meet exactly when their bounding boxes overlap.
    boxes_overlap = np.all(np.maximum(np.minimum(a, b), np.minimum(c, d))
                           <= np.minimum(np.maximum(a, b), np.maximum(c, d)), axis=-1)
    return (s1 * s2 <= 0) & (s3 * s4 <= 0) & (~collinear | boxes_overlap)


def ray_crossings(points, vi, vj) -> np.ndarray:
    """
    Return True where the ray from points (..., 2) towards +x crosses the edge vj -> vi (..., 2).

    Broadcast. The crossing-number rule of points_in_polygon, per edge, with an edge's lower end
    counted and its upper end not.
    """
    points, vi, vj = (np.asarray(p, dtype=float) for p in (points, vi, vj))
    dy = vj[..., 1] - vi[..., 1]
    straddles = (vi[..., 1] > points[..., 1]) != (vj[..., 1] > points[..., 1])
    # px < x of the edge at py, multiplied through by dy (flips for dy < 0).
    lhs = (points[..., 0] - vi[..., 0]) * dy
    rhs = (vj[..., 0] - vi[..., 0]) * (points[..., 1] - vi[..., 1])
    return straddles & ((lhs < rhs) == (dy > 0))


def points_in_polygon(points, vertices) -> np.ndarray:
    """
    Crossing-number test.

    True where points (..., 2) lie inside the polygon with vertices (..., k, 2) (broadcast). Points
    on the boundary may go either way; pair it with an edge test when the boundary matters.
    """
    vi = np.asarray(vertices, dtype=float)
    crossings = ray_crossings(np.asarray(points, dtype=float)[..., None, :], vi,
                              np.roll(vi, 1, axis=-2))
    return np.count_nonzero(crossings, axis=-1) % 2 == 1


def signed_area(vertices: np.ndarray) -> float:
    """Shoelace area, positive for counter-clockwise vertices (k, 2), m^2."""
    return 0.5 * float(np.sum(cross2(vertices, np.roll(vertices, -1, axis=0))))


def _segment_distances(point: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Distances (k,) in m from point (2,) to the edges [v_i, v_i+1] of the chain v (k, 2)."""
    e = np.roll(v, -1, axis=0) - v
    t = np.clip(np.sum((point - v) * e, axis=1) / np.sum(e * e, axis=1), 0.0, 1.0)
    return np.linalg.norm(v + t[:, None] * e - point, axis=1)


def _self_intersection(v: np.ndarray, tiny_length: float) -> str:
    """
    Return the error for the non-simple closed chain v (k, 2).

    GEOS's self-intersection point and, when they can be told, two non-adjacent edges that meet
    there.
    """
    reason = shapely.is_valid_reason(shapely.polygons(v))
    found = re.search(r'\[(\S+) (\S+)\]', reason)
    if found is None:  # GEOS gave no point: pass its reason on
        return f'is not simple ({reason})'
    point = np.array([float(found[1]), float(found[2])])
    near = np.flatnonzero(_segment_distances(point, v) <= tiny_length)
    i, j = np.triu_indices(len(near), 1)
    gap = (near[j] - near[i]) % len(v)
    apart = (gap != 1) & (gap != len(v) - 1)
    where = f'({point[0]:.6g}, {point[1]:.6g})'
    if not apart.any():
        return f'self-intersects at {where} (the polygon is not simple)'
    m = int(np.argmax(apart))
    return f'edges {near[i[m]]} and {near[j[m]]} intersect at {where} (the polygon is not simple)'


def _simplicity_problem(v: np.ndarray) -> str | None:
    """
    Why the closed chain v (k, 2) of finite vertices is not a simple polygon, or None.

    O(k log k): O(k) numpy checks first (their messages are the more precise), then GEOS's
    simplicity test of the ring.
    """
    k = len(v)
    nxt = np.roll(v, -1, axis=0)
    same = np.all(v == nxt, axis=1)
    if same.any():
        i = int(np.argmax(same))
        return (f'vertices {i} and {(i + 1) % k} coincide (consecutive duplicates; do not '
                'repeat the first vertex at the end)')
    extent = np.ptp(v, axis=0)
    tiny = ZERO_AREA_FRACTION * float(extent @ extent)
    spread = np.linalg.svd(v - v.mean(axis=0), compute_uv=False)
    if spread[0] * spread[1] <= tiny:  # all on one line (the area of their spread)
        return 'zero area (its vertices are collinear)'
    # Consecutive edges fold back onto each other: collinear and opposite.
    e, e_next = nxt - v, np.roll(nxt - v, -1, axis=0)
    fold = (cross2(e, e_next) == 0) & (np.sum(e * e_next, axis=1) < 0)
    if fold.any():
        i = int(np.argmax(fold))
        return f'edges {i} and {(i + 1) % k} fold back onto each other (self-overlapping)'
    if not shapely.is_simple(shapely.linearrings(v)):
        return _self_intersection(v, SELF_INTERSECTION_TOLERANCE * float(np.sqrt(extent @ extent)))
    if abs(signed_area(v)) <= tiny:
        return 'zero area'
    return None


def _in_triangle(p: np.ndarray, a, b, c) -> np.ndarray:
    """Return closed point-in-triangle test for a counter-clockwise triangle, p (m, 2)."""
    return ((cross2(b - a, p - a) >= 0) & (cross2(c - b, p - b) >= 0)
            & (cross2(a - c, p - c) >= 0))


def ear_clipped_triangles(v: np.ndarray) -> np.ndarray:
    """
    Triangles (t, 3, 2) of the simple counter-clockwise polygon v (k, 2) by ear clipping.

    The triangles are counter-clockwise or degenerate. O(k^2) to O(k^3) time, O(k) memory: the
    fallback of convex_pieces where shapely lacks constrained_delaunay_triangles (< 2.1).
    """
    idx = list(range(len(v)))
    triangles = []
    while len(idx) > 3:
        for pos in range(len(idx)):
            a, b, c = (v[idx[(pos + s) % len(idx)]] for s in (-1, 0, 1))
            t = cross2(b - a, c - b)
            if t == 0:  # straight (or degenerate) vertex: drop it, the outline is unchanged
                del idx[pos]
                break
            others = [idx[(pos + s) % len(idx)] for s in range(2, len(idx) - 1)]
            if t > 0 and not _in_triangle(v[others], a, b, c).any():
                triangles.append((a, b, c))
                del idx[pos]
                break
        else:  # unreachable for a simple polygon (two-ears theorem)
            raise PolygonError('could not be triangulated (nearly self-touching?)')
    triangles.append(tuple(v[idx]))
    return np.array(triangles, dtype=float).reshape(-1, 3, 2)


def delaunay_triangles(v: np.ndarray) -> np.ndarray:
    """
    Triangles (t, 3, 2) of the simple polygon v (k, 2).

    GEOS's constrained Delaunay triangulation (shapely >= 2.1), whose corners are vertices of v;
    any orientation. O(k log k) typical, O(k) memory.
    """
    parts = shapely.get_parts(shapely.constrained_delaunay_triangles(shapely.polygons(v)))
    return shapely.get_coordinates(parts).reshape(len(parts), 4, 2)[:, :3]


# Non-convex polygons are cut into triangles by GEOS where shapely has it (the wheels of
# the lock); Ubuntu 24.04's shapely 2.0 falls back to ear clipping.
triangulate = (delaunay_triangles if hasattr(shapely, 'constrained_delaunay_triangles')
               else ear_clipped_triangles)


def convex_pieces(v: np.ndarray) -> tuple[np.ndarray, ...]:
    """
    Convex counter-clockwise pieces (m, 2) whose union is the simple CCW polygon v (k, 2), m.

    v itself (collinear vertices dropped) when convex, else triangles of ``triangulate`` (their
    corners are vertices of v, so the cover is exact).
    """
    turn = cross2(v - np.roll(v, 1, axis=0), np.roll(v, -1, axis=0) - v)
    if np.all(turn >= 0):
        return (v[turn > 0],)
    tri = triangulate(v)
    orientation = cross2(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
    tri = np.where((orientation < 0)[:, None, None], tri[:, ::-1], tri)
    return tuple(tri[orientation != 0])  # zero-area triangles cover nothing


@dataclass(frozen=True, eq=False)
class Polygon:
    """
    A validated simple obstacle polygon, inertial frame, m.

    vertices: (k, 2) as given, reordered counter-clockwise if they were clockwise
    (read-only); id: an optional name; pieces: convex CCW pieces covering it (the
    polygon itself if convex, else triangles), for the obstruction map.
    max_vertices: refuse more vertices than this (None: no limit); not stored.
    Constructing one validates it in O(k log k) (PolygonError with the reason).
    """

    vertices: np.ndarray
    id: str | None = None  # noqa: A003
    max_vertices: InitVar[int | None] = MAX_VERTICES
    pieces: tuple[np.ndarray, ...] = field(init=False, repr=False)

    def __post_init__(self, max_vertices: int | None):
        try:
            v = np.array(self.vertices, dtype=float)
        except (TypeError, ValueError):
            raise PolygonError('vertices must be a list of [x, y] numbers, got '
                               + plain_repr(self.vertices))
        if v.ndim != 2 or v.shape[1] != 2:
            raise PolygonError(f'vertices must be a list of [x, y] pairs, got shape {v.shape}')
        if len(v) < 3:
            raise PolygonError(f'needs at least 3 vertices, got {len(v)}')
        if max_vertices is not None and len(v) > max_vertices:
            raise PolygonError(f'has {len(v)} vertices, more than the limit of {max_vertices} '
                               '(max_vertices)')
        bad = ~np.all(np.isfinite(v), axis=1)
        if bad.any():
            raise PolygonError(f'vertex {int(np.argmax(bad))} is not finite: {v[bad][0].tolist()}')
        problem = _simplicity_problem(v)
        if problem:
            raise PolygonError(problem)
        if signed_area(v) < 0:
            v = v[::-1].copy()
        v.flags.writeable = False
        object.__setattr__(self, 'vertices', v)
        object.__setattr__(self, 'pieces', convex_pieces(v))

    @property
    def area(self) -> float:
        """Area, m^2 (positive)."""
        return signed_area(self.vertices)

    @property
    def edges(self) -> np.ndarray:
        """Edges (k, 2, 2): (start, end) of each, counter-clockwise."""
        return np.stack((self.vertices, np.roll(self.vertices, -1, axis=0)), axis=1)


def validate_polygons(items, max_vertices: int | None = MAX_VERTICES) -> tuple[Polygon, ...]:
    """
    Return validated obstacles from a list of Polygon, (k, 2) array-likes, or mappings.

    Mappings: ``{id: ..., polygon: [[x, y], ...]}``.

    Polygon items pass through as they are (already validated: O(1) each, and the vertex
    limit is not applied to them again); the others are validated in O(k log k) and
    refused above max_vertices vertices each (None: no limit).
    Raises PolygonError naming the obstacle's index, its id and the reason (including
    an id used twice).
    """
    result, seen = [], {}
    for index, item in enumerate(items):
        poly_id = None
        if isinstance(item, Mapping):
            poly_id = None if item.get('id') is None else str(item['id'])
            if 'polygon' not in item:
                raise PolygonError("has no 'polygon' (a list of [x, y] vertices)", index, poly_id)
            vertices = item['polygon']
        elif isinstance(item, Polygon):
            poly_id, vertices = item.id, item.vertices
        else:
            vertices = item
        if poly_id is not None:
            if poly_id in seen:
                raise PolygonError(f"id repeats obstacle {seen[poly_id]}'s", index, poly_id)
            seen[poly_id] = index
        if isinstance(item, Polygon):
            result.append(item)
            continue
        try:
            result.append(Polygon(vertices, poly_id, max_vertices))
        except PolygonError as exc:
            raise PolygonError(exc.reason, index, poly_id) from None
    return tuple(result)


def changed_polygons(before, after) -> tuple[Polygon, ...]:
    """
    Return the validated polygons of ``before`` or ``after`` that are not in both.

    Each an obstacle removed, added, or moved (its old and its new polygon): one counts as
    in both when the other set holds one of the same id and the same vertices (m, as
    stored: counter-clockwise), as often. Those of ``before`` first, each set's in its order.
    """
    def key(poly):
        return poly.id, poly.vertices.shape, poly.vertices.tobytes()
    before, after = validate_polygons(before), validate_polygons(after)
    left, right = Counter(map(key, before)), Counter(map(key, after))
    gone, new = left - right, right - left
    changed = []
    for polygons, surplus in ((before, gone), (after, new)):
        for poly in polygons:
            if surplus[key(poly)] > 0:
                surplus[key(poly)] -= 1
                changed.append(poly)
    return tuple(changed)
