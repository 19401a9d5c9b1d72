"""Obstacle polygons: validation with index, id and reason; orientation; convex pieces;
the closed segment and containment predicates."""

import numpy as np
import pytest

from ffsr_core.cspace.polygons import (Polygon, PolygonError, points_in_polygon,
                                       segments_intersect, validate_polygons)

TRIANGLE = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
# A non-convex "arrow" with a reflex vertex and a collinear vertex on its base.
ARROW = [[0.0, 0.0], [1.0, 0.0], [2.0, 0.0], [2.0, 2.0], [1.0, 0.8], [0.0, 2.0]]


def test_either_orientation_is_stored_counter_clockwise_with_ids():
    ccw, cw = validate_polygons([TRIANGLE, {"id": "b", "polygon": TRIANGLE[::-1]}])
    assert ccw.area == pytest.approx(0.5) and cw.area == pytest.approx(0.5)
    assert cw.id == "b" and ccw.id is None
    np.testing.assert_array_equal(np.sort(cw.vertices, axis=0), np.sort(ccw.vertices, axis=0))
    assert not cw.vertices.flags.writeable
    assert validate_polygons([cw])[0] is cw


@pytest.mark.parametrize("vertices, reason", [
    ([[0, 0], [1, 0]], "at least 3 vertices"),
    ([[0, 0], [1, 0], [np.nan, 1]], "vertex 2 is not finite"),
    ([[0, 0], [1, 0], [np.inf, 1]], "vertex 2 is not finite"),
    ([[0, 0], [1, 1], [2, 2]], "zero area"),
    ([[0, 0], [1, 0], [1, 0], [0, 1]], "vertices 1 and 2 coincide"),
    ([[0, 0], [1, 0], [0, 1], [0, 0]], "vertices 3 and 0 coincide"),
    ([[0, 0], [1, 1], [1, 0], [0, 1]], "edges 0 and 2 intersect"),          # bow tie
    ([[0, 0], [2, 0], [2, 2], [1, 0], [0, 2]], "intersect"),               # vertex on an edge
    ([[0, 0], [2, 0], [1, 0], [1, 1]], "fold back"),                        # spike back on an edge
    ([[0, 0], [2, 0], [2, 1], [1, 1], [1, -1], [0, 1]], "intersect"),      # crossing loop
    ("abc", "list of"),
    ([[0, 0, 0], [1, 0, 0], [0, 1, 0]], "pairs"),
])
def test_bad_polygons_are_reported_with_index_id_and_reason(vertices, reason):
    with pytest.raises(PolygonError, match=reason) as info:
        validate_polygons([TRIANGLE, {"id": "bad", "polygon": vertices}])
    assert info.value.index == 1 and info.value.id == "bad"
    assert str(info.value).startswith("obstacle 1 (id 'bad'): ")
    assert isinstance(info.value, ValueError)


def test_missing_polygon_and_repeated_ids_are_reported():
    with pytest.raises(PolygonError, match="obstacle 0 .*no 'polygon'"):
        validate_polygons([{"id": "x", "vertices": TRIANGLE}])
    with pytest.raises(PolygonError, match="obstacle 2 \\(id 'a'\\): id repeats obstacle 0's"):
        validate_polygons([{"id": "a", "polygon": TRIANGLE}, TRIANGLE,
                           {"id": "a", "polygon": ARROW}])
    with pytest.raises(PolygonError, match="^polygon: needs at least 3"):
        Polygon([[0, 0], [1, 1]])


def test_convex_pieces_cover_the_polygon_exactly():
    rng = np.random.default_rng(1)
    for vertices in (ARROW, ARROW[::-1], [[0, 0], [3, 0], [3, 1], [1, 1], [1, 3], [0, 3]]):
        poly = Polygon(vertices)
        assert sum(Polygon(p).area for p in poly.pieces) == pytest.approx(poly.area)
        points = rng.uniform(-0.5, 3.5, (4000, 2))
        in_any = np.any([points_in_polygon(points, p) for p in poly.pieces], axis=0)
        np.testing.assert_array_equal(in_any, points_in_polygon(points, poly.vertices))
    square = Polygon([[0, 0], [1, 0], [2, 0], [2, 2], [0, 2]])
    assert len(square.pieces) == 1 and len(square.pieces[0]) == 4  # collinear vertex dropped


def test_segment_intersection_is_closed():
    a, b = np.array([0.0, 0.0]), np.array([2.0, 0.0])
    cases = {
        ((1, -1), (1, 1)): True,     # proper crossing
        ((2, 0), (3, 1)): True,      # shared end point
        ((1, 0), (1, 1)): True,      # T junction
        ((1, 0), (3, 0)): True,      # collinear overlap
        ((2.5, 0), (3, 0)): False,   # collinear, apart
        ((0, 1), (2, 1)): False,     # parallel
        ((1, 1e-12), (2, 1)): False,  # just clear
        ((1, 0), (1, 0)): True,      # a point on the segment
        ((1, 1), (1, 1)): False,     # a point off it
    }
    for (c, d), expected in cases.items():
        c, d = np.array(c, float), np.array(d, float)
        assert bool(segments_intersect(a, b, c, d)) is expected, (c, d)
        assert bool(segments_intersect(c, d, a, b)) is expected, (c, d)


def test_points_in_polygon_broadcasts_over_polygons():
    squares = np.array([[[0, 0], [1, 0], [1, 1], [0, 1]], [[2, 0], [3, 0], [3, 1], [2, 1]]], float)
    inside = points_in_polygon(np.array([[0.5, 0.5], [0.5, 0.5]]), squares)
    assert inside.tolist() == [True, False]
