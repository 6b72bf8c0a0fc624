"""The core's geometry helpers through the binding: convex decomposition of
polygons with holes and connected components of a boolean grid."""

from __future__ import annotations

import numpy as np
import pytest

from apapf import InvalidInputError, _core


def _square(cx: float, cy: float, r: float) -> np.ndarray:
    return np.array([[cx - r, cy - r], [cx + r, cy - r], [cx + r, cy + r], [cx - r, cy + r]], dtype=float)


def _area(p: np.ndarray) -> float:
    x, y = p[:, 0], p[:, 1]
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


def _convex(p: np.ndarray) -> bool:
    d = np.roll(p, -1, axis=0) - p
    cross = d[:, 0] * np.roll(d[:, 1], -1) - d[:, 1] * np.roll(d[:, 0], -1)
    return bool(np.all(cross >= -1e-12))


def test_convex_parts_cover_a_polygon_with_a_hole():
    """The core decomposes polygons with holes (the CommonRoad off-road area), so
    the Python copy of the decomposition is gone."""
    parts = _core.convex_parts(_square(5, 5, 5), [_square(5, 5, 2)])
    assert sum(_area(p) for p in parts) == pytest.approx(100 - 16)
    assert all(_area(p) > 0 and _convex(p) for p in parts)
    assert len(parts) < 16  # merged, not one part per triangle
    shapely = pytest.importorskip("shapely")
    union = shapely.union_all([shapely.Polygon(p) for p in parts])
    ring = shapely.Polygon(_square(5, 5, 5), [_square(5, 5, 2)])
    assert union.symmetric_difference(ring).area < 1e-9


def test_convex_parts_errors_name_the_ring():
    with pytest.raises(InvalidInputError, match=r"holes\[1\].*not inside"):
        _core.convex_parts(_square(5, 5, 5), [_square(3, 3, 1), _square(9, 5, 2)])
    with pytest.raises(InvalidInputError, match="outer"):
        _core.convex_parts(np.zeros((2, 2)))
    with pytest.raises(InvalidInputError, match="holes"):
        _core.convex_parts(_square(5, 5, 5), 3)
    with pytest.raises(InvalidInputError, match=r"holes\[0\].*finite"):
        _core.convex_parts(_square(5, 5, 5), [np.array([[1, 1], [2, np.nan], [1, 2]], dtype=float)])
    assert len(_core.convex_parts(_square(0, 0, 1))) == 1


def test_grid_components_label_in_first_cell_order():
    mask = np.array(
        [
            [1, 1, 0, 0, 1],
            [0, 1, 0, 1, 1],
            [0, 0, 1, 0, 0],
            [1, 0, 0, 0, 1],
        ],
        dtype=bool,
    )
    four = _core.grid_components(mask, connectivity=4)
    assert four.dtype == np.int64 and four.shape == mask.shape
    assert four.tolist() == [
        [0, 0, -1, -1, 1],
        [-1, 0, -1, 1, 1],
        [-1, -1, 2, -1, -1],
        [3, -1, -1, -1, 4],
    ]
    eight = _core.grid_components(mask)
    assert eight[2, 2] == eight[0, 0] == eight[1, 3] and eight[3, 0] != eight[0, 0]
    assert _core.grid_components(np.zeros((0, 3), dtype=bool)).shape == (0, 3)


def test_grid_components_errors_name_the_argument():
    with pytest.raises(InvalidInputError, match="mask.*bool"):
        _core.grid_components(np.zeros((2, 2)))
    with pytest.raises(InvalidInputError, match="mask.*shape"):
        _core.grid_components(np.zeros(3, dtype=bool))
    with pytest.raises(InvalidInputError, match="connectivity"):
        _core.grid_components(np.zeros((2, 2), dtype=bool), connectivity=6)


def _bfs_labels(mask: np.ndarray) -> np.ndarray:
    """Independent oracle: 4-neighbour flood fill in row-major order of first cells."""
    from collections import deque

    labels = np.full(mask.shape, -1, dtype=np.int64)
    label = 0
    for i, j in zip(*np.nonzero(mask)):
        if labels[i, j] >= 0:
            continue
        labels[i, j] = label
        queue = deque([(i, j)])
        while queue:
            a, b = queue.popleft()
            for u, v in ((a + 1, b), (a - 1, b), (a, b + 1), (a, b - 1)):
                if 0 <= u < mask.shape[0] and 0 <= v < mask.shape[1] and mask[u, v] and labels[u, v] < 0:
                    labels[u, v] = label
                    queue.append((u, v))
        label += 1
    return labels


@pytest.mark.parametrize("density", [0.3, 0.55, 0.7])
def test_grid_components_match_a_flood_fill(density):
    """The labels the benchmark's ROS task rule used to compute in Python."""
    mask = np.random.default_rng(7).random((60, 80)) < density
    assert np.array_equal(_core.grid_components(mask, connectivity=4), _bfs_labels(mask))
