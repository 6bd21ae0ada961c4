"""The plant's rendered frame against an independent pinhole camera (``crs_gym.plant``): markers
appear where the documented camera puts them, of their colour and size; the floor is grey,
visual-only, with its top at z = 0 under the workspace; the arm stands on it.

The camera is the one :meth:`A460Plant.render` documents, rebuilt here from its numbers:
PyBullet's yaw-pitch camera with z up puts the eye at ``target + d (cos p sin y, -cos p cos y,
-sin p)`` (``b3ComputeViewMatrixFromYawPitchRoll``: the offset ``(0, -d, 0)`` turned by pitch
about x, then by yaw about z), looking at the target with z up, and an OpenGL perspective of
vertical field of view ``fov`` and aspect ``width / height`` maps it to pixels.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.typing import NDArray

from crs_gym.motor import A460_MOTOR
from crs_gym.plant import A460Plant

#: Wider than high, so that a swapped width and height or aspect ratio shows.
WIDTH, HEIGHT = 640, 400
TARGET = np.array([0.32, 0.0, 0.28])
DISTANCE, YAW, PITCH, FOV = 1.0, math.radians(50.0), math.radians(-25.0), math.radians(45.0)
#: Two markers near the frame's top corners, where a degree of yaw, pitch, roll or field of
#: view moves them by 6 px or more, and their colours.
MARKERS = {
    (255, 0, 0): np.array([0.85, -0.15, 0.65]),
    (0, 255, 0): np.array([0.6, -0.5, 0.65]),
}
RADIUS = 0.01
BACKGROUND = (255, 255, 255)


def eye() -> NDArray[np.float64]:
    """The camera's position (m)."""
    offset = [math.cos(PITCH) * math.sin(YAW), -math.cos(PITCH) * math.cos(YAW), -math.sin(PITCH)]
    return TARGET + DISTANCE * np.array(offset)


def camera(point: NDArray[np.float64]) -> tuple[float, float, float]:
    """A world point's pixel (column, row) and depth (m). TinyRenderer fills pixel (i, j) when
    the viewport point (i, height - 1 - j) is covered, the viewport's y pointing up."""
    forward = (TARGET - eye()) / DISTANCE
    right = np.cross(forward, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, forward)
    r = np.asarray(point) - eye()
    depth = float(r @ forward)
    half_height = math.tan(FOV / 2) * depth
    x, y = r @ right / (half_height * WIDTH / HEIGHT), r @ up / half_height
    return (x + 1) / 2 * WIDTH, HEIGHT - 1 - (y + 1) / 2 * HEIGHT, depth


def pixel(frame: NDArray[np.uint8], point: list[float]) -> tuple[int, ...]:
    """The colour of the pixel a world point falls on."""
    col, row, _ = camera(np.array(point))
    return tuple(int(v) for v in frame[round(row), round(col)])


@pytest.fixture
def plant():
    p = A460Plant(A460_MOTOR, 1e-3)
    yield p
    p.close()


def test_markers_appear_where_a_pinhole_camera_puts_them_in_their_colour_and_size(plant) -> None:
    for rgb, point in MARKERS.items():
        plant.add_markers(point[None], RADIUS, (*(c / 255 for c in rgb), 1.0))
    frame = plant.render(WIDTH, HEIGHT)
    assert frame.shape == (HEIGHT, WIDTH, 3) and frame.dtype == np.uint8
    pixels = frame.astype(int)
    for rgb, point in MARKERS.items():
        lit = np.array(rgb) > 0
        # Shading darkens the marker's own channel, never lights the others.
        mask = (pixels[:, :, lit] > 60).all(axis=2) & (pixels[:, :, ~lit] < 40).all(axis=2)
        rows, cols = np.nonzero(mask)
        col, row, depth = camera(point)
        assert abs(cols.mean() - col) < 0.5 and abs(rows.mean() - row) < 0.5, (rgb, col, row)
        focal = HEIGHT / 2 / math.tan(FOV / 2)  # px
        seen = math.sqrt(mask.sum() / math.pi)  # the disc's radius (px)
        assert seen == pytest.approx(focal * RADIUS / depth, rel=0.2), rgb


def test_the_floor_is_grey_visual_only_with_its_top_at_zero_under_the_arm(plant) -> None:
    bare = plant.render(WIDTH, HEIGHT)
    floor = plant.add_floor()
    c = plant.client
    assert c.getDynamicsInfo(floor, -1)[0] == 0.0  # no mass
    assert c.getCollisionShapeData(floor, -1) == ()  # nothing to collide with
    ((_, link, geometry, size, _, local, _, rgba),) = c.getVisualShapeData(floor)
    assert (link, geometry) == (-1, 3)  # the base's box (pybullet.GEOM_BOX)
    (x, y, z), orientation = c.getBasePositionAndOrientation(floor)
    np.testing.assert_allclose(local, 0.0)
    np.testing.assert_allclose(orientation, [0.0, 0.0, 0.0, 1.0])
    np.testing.assert_allclose([x, y, z + size[2] / 2], [0.2, 0.0, 0.0], atol=1e-12)  # top
    np.testing.assert_allclose(size, [1.6, 1.6, 0.01], atol=1e-12)
    np.testing.assert_allclose(rgba, [0.85, 0.85, 0.82, 1.0], atol=1e-7)
    for _ in range(10):
        plant.step(np.zeros(3))
    np.testing.assert_allclose(c.getBasePositionAndOrientation(floor)[0], [x, y, z])

    frame = plant.render(WIDTH, HEIGHT)
    assert pixel(bare, [0.1, 0.3, 0.0]) == BACKGROUND
    r, g, b = pixel(frame, [0.1, 0.3, 0.0])  # lit grey: 0.85 : 0.85 : 0.82
    assert 120 < r == g < 250 and b == pytest.approx(r * 0.82 / 0.85, abs=2)
    assert pixel(frame, [-0.55, 0.0, 0.0]) == pixel(frame, [0.2, 0.75, 0.0]) == (r, g, b)
    # Just past its far edges (x = -0.6, y = 0.8) the background shows.
    assert pixel(frame, [-0.65, 0.0, 0.0]) == pixel(frame, [0.2, 0.85, 0.0]) == BACKGROUND
    # The arm's base column stands on it, in neither colour.
    assert pixel(frame, [0.0, 0.0, 0.1]) not in ((r, g, b), BACKGROUND)
