import math

import numpy as np
import pytest

from herd.world.actions import action_to_goal, check_action, path_pushes_box, pixel_distances


def test_centre_pixel_is_the_robot_and_top_row_is_ahead():
    pose = np.array([0.0, 0.0, 0.0])  # facing +x
    assert np.allclose(action_to_goal(48 * 96 + 48, pose, 10, 10), [0, 0])
    ahead = action_to_goal(0 * 96 + 48, pose, 10, 10)  # row 0: 5 m forward
    assert np.allclose(ahead, [5.0, 0.0])


def test_offsets_follow_reference_formula_and_rotate_with_heading():
    pose = np.array([1.0, -1.0, math.pi / 2])  # facing +y
    row, col = 38, 58  # 10 px right, 10 px forward
    goal = action_to_goal(row * 96 + col, pose, 10, 10)
    right, fwd = -5 + col / 9.6, 5 - row / 9.6
    # facing +y: forward is +y, right is +x
    assert np.allclose(goal, [1.0 + right, -1.0 + fwd])


def test_goal_is_clipped_to_the_room_along_the_ray():
    pose = np.array([4.0, 0.0, 0.0])
    goal = action_to_goal(0 * 96 + 48, pose, 10, 5)  # 5 m ahead, room ends at x = 5
    assert np.allclose(goal, [5.0, 0.0])
    pose = np.array([0.0, 2.0, 0.0])
    goal = action_to_goal(0 * 96 + 0, pose, 10, 5)  # 5 m ahead and 5 m left: y clipped at 2.5
    assert goal[1] == pytest.approx(2.5) and 0 < goal[0] < 5
    assert goal[0] / (goal[1] - 2.0) == pytest.approx(1.0)


@pytest.mark.parametrize("bad", [-1, 9216, 3.5, "x", None])
def test_bad_actions_raise_one_clear_error(bad):
    with pytest.raises(ValueError, match="0..9215"):
        check_action(bad)


def test_box_in_path():
    box = np.array([[[1.78, -0.22], [2.22, -0.22], [2.22, 0.22], [1.78, 0.22]]])
    assert path_pushes_box(np.array([[0, 0], [4, 0]]), box)
    assert path_pushes_box(np.array([[0, 0.4], [4, 0.4]]), box)  # within the 0.22 buffer
    assert not path_pushes_box(np.array([[0, 0.6], [4, 0.6]]), box)
    assert not path_pushes_box(np.array([[0, 0], [4, 0]]), box[:0])


def test_pixel_distances_match_the_goal_of_each_pixel_in_open_space():
    dist = pixel_distances()
    pose = np.array([0.0, 0.0, 0.3])
    for action in (0, 4000, 4656, 9215):  # far corner, mid-range, next to the robot, the other corner
        goal = action_to_goal(action, pose, room_length=100.0, room_width=100.0)  # a room too big to clip
        assert dist[action] == pytest.approx(np.hypot(*goal), abs=1e-9)
    assert dist.min() < 0.11 and (dist < 0.6).sum() > 50  # pixels next to the robot: under the arrival radius
