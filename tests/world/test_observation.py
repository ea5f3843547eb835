"""Observation encoding (reference §5): values, mask, orientation, distance scale, agreement with scipy."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import ndimage

from herd.world.grid import (
    MapGeometry,
    configuration_spaces,
    distance_field,
    rasterize_polygons,
    static_obstacle_map,
)
from herd.world.layout import sample_layout
from herd.world.observation import (
    ObservationBuilder,
    low_dim_state,
    robot_footprint,
    robot_mask,
    rotation_source_coords,
    scale_distance,
)

H = 0.22  # half box size
BOX = np.array([(-H, -H), (H, -H), (H, H), (-H, H)])


def _square(cx: float, cy: float) -> np.ndarray:
    return BOX + (cx, cy)


@pytest.fixture(scope="module")
def empty_room():
    """10 x 10 m empty room with a receptacle field that is 0 everywhere."""
    lay = sample_layout("large_empty", np.random.RandomState(0))
    geom = MapGeometry.for_room(lay.room_length, lay.room_width)
    obst = static_obstacle_map(geom, lay.static_polygons)
    return lay, geom, obst


def _builder(empty_room, rec_field=None):
    lay, geom, obst = empty_room
    field = np.zeros((geom.rows, geom.cols)) if rec_field is None else rec_field
    return ObservationBuilder(geom, obst, lay.receptacle, field)


def _zero(geom):
    return np.zeros((geom.rows, geom.cols))


def test_shape_dtype_and_semantic_values(empty_room):
    lay, geom, _ = empty_room
    b = _builder(empty_room)
    # Facing +x from (2.5, 3.0): the wall x=5 is 2.5 m ahead, the receptacle ahead-left, a box 1.5 m behind.
    pose = np.array([2.5, 3.0, 0.0])
    obs = b.build(pose, np.stack([_square(1.0, 3.0)]), _zero(geom))
    assert obs.dtype == np.uint8 and obs.shape == (4, 96, 96)
    ch = obs[0]
    assert set(np.unique(ch)) == {0, 31, 95, 127, 159}
    assert ch[48, 48] == 159  # robot, drawn last
    assert ch[48 - 31, 48] == 0  # wall 3.2 m ahead (beyond x = 5)
    assert ch[48 - 17, 48 - 12] == 95  # receptacle centre (4.25, 4.25): 1.75 m ahead, 1.25 m left
    assert ch[48 + 14, 48] == 127  # box 1.5 m behind
    assert ch[48, 48 + 20] == 31  # floor 2 m to the right


def test_robot_footprint_pixels(empty_room):
    geom = empty_room[1]
    obs = _builder(empty_room).build(np.array([0.0, 0.0, 1.0]), np.zeros((0, 4, 2)), _zero(geom))
    robot = obs[0] == 159
    rows, cols = np.nonzero(robot)
    # footprint is 0.6 m long (about 6 px) and up to 1.06 m wide (about 10 px); forward = up
    assert 5 <= np.ptp(rows) + 1 <= 8 and 9 <= np.ptp(cols) + 1 <= 12
    assert abs(rows.mean() - 48) < 1.5 and abs(cols.mean() - 48) < 1.5
    # the wide (bumper) end of the trapezoid is in front: top rows are wider than bottom rows
    assert robot[rows.min()].sum() > robot[rows.max()].sum()


def test_robot_mask_channel_is_exact_disc(empty_room):
    geom = empty_room[1]
    obs = _builder(empty_room).build(np.array([0.3, -1.0, 2.0]), np.zeros((0, 4, 2)), _zero(geom))
    i, j = np.mgrid[0:96, 0:96]
    disc = np.hypot(i + 0.5 - 48, j + 0.5 - 48) < 6
    assert np.array_equal(obs[1] == 255, disc)
    assert (obs[1] == 255).sum() == 112 and set(np.unique(obs[1])) == {0, 255}
    assert robot_mask().sum() == 112


@pytest.mark.parametrize("theta", [0.0, 0.7, math.pi / 2, 2.5, math.pi, -2.0, 5.0, 11.0])
def test_orientation_forward_up_left_left(empty_room, theta):
    geom = empty_room[1]
    b = _builder(empty_room)
    x, y = -0.5, 0.4
    fwd = np.array([math.cos(theta), math.sin(theta)])
    left = np.array([-math.sin(theta), math.cos(theta)])
    for direction, expect in ((fwd, (48 - 19.2, 48)), (left, (48, 48 - 19.2)), (-left, (48, 48 + 19.2))):
        cx, cy = np.array([x, y]) + 2.0 * direction
        obs = b.build(np.array([x, y, theta]), np.stack([_square(cx, cy)]), _zero(geom))
        rows, cols = np.nonzero(obs[0] == 127)
        assert len(rows) > 10
        # pixel conventions (truncation, floor, inclusive fill, rotation about 67.5) shift by up to ~2 px
        assert abs(rows.mean() - expect[0]) < 2.5 and abs(cols.mean() - expect[1]) < 2.5


def test_distance_channels_scale_and_min(empty_room):
    lay, geom, _ = empty_room
    # receptacle field: 100 px + the column index, so its local minimum is far from 0 before subtraction
    jj = np.broadcast_to(np.arange(geom.cols, dtype=np.float64), (geom.rows, geom.cols))
    b = _builder(empty_room, rec_field=100.0 + jj)
    pose = np.array([0.0, 0.0, math.pi / 2])  # facing +y: no rotation, image columns = global columns
    pi, pj = geom.world_to_pixel(pose[:2])
    ii, jg = np.mgrid[0 : geom.rows, 0 : geom.cols]
    robot_field = np.hypot(ii - pi, jg - pj)  # Euclidean pixels from the robot pixel
    obs = b.build(pose, np.zeros((0, 4, 2)), robot_field)
    assert obs[2].min() == 0 and obs[3].min() == 0
    assert obs[2][48, 48] == 0
    per_m = 255 * 0.25 / 14.142
    assert per_m == pytest.approx(4.508, abs=1e-3)
    k = np.arange(0, 48)
    ahead = obs[2][48 - k, 48].astype(float)
    expect = k / 9.6 * per_m
    assert np.all(np.abs(ahead - expect) < 1.01)
    slope = np.polyfit(k / 9.6, ahead, 1)[0]
    assert slope == pytest.approx(per_m, rel=0.03)
    # receptacle channel: value grows left to right by 1 px of distance per column, from 0
    row = obs[3][48].astype(float)
    assert row[0] == 0
    assert np.all(np.abs(row - np.arange(96) / 9.6 * per_m) < 1.01)
    assert scale_distance(np.array([9.6]))[0] == pytest.approx(0.25 / 14.142, rel=1e-4)


def _literal(geom, obst, receptacle, boxes, pose, robot_field, rec_field):
    """Reference path on the whole global map: rasterise, crop 136, scipy rotate order 0, centre crop."""
    seg = np.where(obst != 0, 0.0, 1.0)
    rec = rasterize_polygons(geom, [receptacle], np.zeros(obst.shape, np.uint8), 1)
    seg[rec > 0] = 3
    for poly in boxes:
        rasterize_polygons(geom, [poly], seg, 4)
    rasterize_polygons(geom, [robot_footprint(pose)], seg, 5)
    pad = 80
    pi, pj = geom.world_to_pixel(pose[:2]) + pad
    out = []
    for k, g in enumerate([seg / 8, scale_distance(robot_field), scale_distance(rec_field)]):
        crop = np.pad(g, pad)[pi - 68 : pi + 68, pj - 68 : pj + 68]
        rot = ndimage.rotate(crop, 90 - np.degrees(pose[2]), order=0)
        a, c = rot.shape
        local = rot[a // 2 - 48 : a // 2 + 48, c // 2 - 48 : c // 2 + 48]
        out.append(local - local.min() if k else local)
    out.insert(1, robot_mask())
    return (np.stack(out) * 255).astype(np.uint8)


@pytest.mark.parametrize("layout_name,seed", [("large_columns", 3), ("small_columns", 1), ("large_divider", 2)])
def test_agreement_with_literal_scipy_path(layout_name, seed):
    lay = sample_layout(layout_name, np.random.RandomState(seed))
    geom = MapGeometry.for_room(lay.room_length, lay.room_width)
    obst = static_obstacle_map(geom, lay.static_polygons)
    cs = configuration_spaces(obst)
    rc = geom.world_to_pixel(lay.receptacle_center)
    rec_field, _ = distance_field(cs.free, tuple(cs.nearest_free[:, rc[0], rc[1]]))
    builder = ObservationBuilder(geom, obst, lay.receptacle, rec_field)
    rng = np.random.default_rng(seed)
    boxes = lay.box_centers[:, None, :] + BOX  # axis-aligned, as at reset ...
    ang = rng.uniform(0, 2 * np.pi, len(boxes))  # ... and rotated, as after pushing
    rot = np.stack([np.cos(ang), np.sin(ang), -np.sin(ang), np.cos(ang)], -1).reshape(-1, 2, 2)
    turned = lay.box_centers[:, None, :] + BOX @ rot
    same = total = 0
    for t in range(12):
        hl, hw = lay.room_length / 2, lay.room_width / 2
        pose = np.array([rng.uniform(-hl, hl), rng.uniform(-hw, hw), rng.uniform(-8, 8)])
        if t == 0:
            pose[:2] = (hl + 1.3, hw + 1.5)  # outside the room: the crop leaves the global map
        src = geom.world_to_pixel(pose[:2])
        robot_field, _ = distance_field(cs.free, tuple(cs.nearest_free[:, src[0], src[1]]))
        bx = boxes if t % 2 else turned
        got = builder.build(pose, bx, robot_field)
        ref = _literal(geom, obst, lay.receptacle, bx, pose, robot_field, rec_field)
        same += int((got == ref).sum())
        total += got.size
    frac = same / total
    print(f"\n{layout_name}: fast vs literal scipy path identical on {frac:.6%} of {total} pixels")
    assert frac >= 0.99


def test_rotation_gather_equals_scipy_rotate_on_index_image():
    crop = (np.arange(136 * 136) + 1.0).reshape(136, 136)  # value = 1 + source index, 0 = outside
    rng = np.random.default_rng(0)
    angles = [0.0, 90.0, 45.0, -45.0, 135.0, 180.0, 270.0, 1e-9, *rng.uniform(-720, 720, 40)]
    bad = 0
    for a in angles:
        rot = ndimage.rotate(crop, a, order=0)
        h, w = rot.shape
        ref = rot[h // 2 - 48 : h // 2 + 48, w // 2 - 48 : w // 2 + 48]
        rows, cols, valid = rotation_source_coords(a)
        got = np.where(valid, crop[rows, cols], 0.0)
        bad += int((got != ref).sum())
    assert bad == 0


def test_bad_inputs(empty_room):
    lay, geom, obst = empty_room
    with pytest.raises(ValueError, match="static_obstacles"):
        ObservationBuilder(geom, obst[:-1], lay.receptacle, _zero(geom))
    with pytest.raises(ValueError, match="receptacle"):
        ObservationBuilder(geom, obst, np.zeros(3), _zero(geom))
    b = _builder(empty_room)
    with pytest.raises(ValueError, match="robot_pose"):
        b.build(np.array([0.0, np.nan, 0.0]), np.zeros((0, 4, 2)), _zero(geom))
    with pytest.raises(ValueError, match="robot_field"):
        b.build(np.zeros(3), np.zeros((0, 4, 2)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="box_polygons"):
        b.build(np.zeros(3), np.zeros((2, 4)), _zero(geom))


def test_receptacle_mask_form_equals_polygon_form(empty_room):
    lay, geom, obst = empty_room
    mask = rasterize_polygons(geom, [lay.receptacle], np.zeros(obst.shape, np.uint8), 1)
    pose, boxes = np.array([3.0, 3.0, 0.3]), np.stack([_square(2.0, 2.0)])
    a = ObservationBuilder(geom, obst, lay.receptacle, _zero(geom)).build(pose, boxes, _zero(geom))
    b = ObservationBuilder(geom, obst, mask, _zero(geom)).build(pose, boxes, _zero(geom))
    assert np.array_equal(a, b) and (a[0] == 95).sum() > 100


def test_low_dim_state_order_and_padding():
    robot = np.array([(-0.3, -0.35), (0.3, -0.35), (0.3, 0.35), (-0.3, 0.35)])
    rec = np.array([(3.5, 3.5), (3.5, 5.0), (5.0, 5.0), (5.0, 3.5)])
    rec_c = np.array([4.25, 4.25])
    boxes = np.array([(3.0, 3.0), (0.5, 0.0), (1.0, 1.0), (-2.0, 0.0), (0.0, 0.2)])
    s = low_dim_state(robot, boxes, np.zeros(2), rec_c, rec)
    assert s.dtype == np.float32 and s.shape == (24,)
    np.testing.assert_allclose(s[:8], robot.ravel())
    np.testing.assert_allclose(s[8:16], [0.0, 0.2, 0.5, 0.0, 1.0, 1.0, -2.0, 0.0])
    np.testing.assert_allclose(s[16:], rec.ravel())
    # nearest to a robot at (3, 2): (3, 3) first
    s2 = low_dim_state(robot, boxes, np.array([3.0, 2.0]), rec_c, rec)
    np.testing.assert_allclose(s2[8:10], [3.0, 3.0])
    # fewer than 4 boxes: padded with the receptacle centre
    s3 = low_dim_state(robot, boxes[:2], np.zeros(2), rec_c, rec)
    np.testing.assert_allclose(s3[8:16], [0.5, 0.0, 3.0, 3.0, 4.25, 4.25, 4.25, 4.25])
    s4 = low_dim_state(robot, np.zeros((0, 2)), np.zeros(2), rec_c, rec)
    np.testing.assert_allclose(s4[8:16], np.tile(rec_c, 4))
    with pytest.raises(ValueError, match="receptacle"):
        low_dim_state(robot, boxes, np.zeros(2), rec_c, rec[:3])
