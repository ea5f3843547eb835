"""trace_mismatches: what the shipped-checkpoint tests hold a replay to, so each kind of difference must show."""

import copy

from herd.evaluation.trace import trace_mismatches

TRACE = [
    {
        "action": 5,
        "shortest_path_pushes": False,
        "waypoints": [[0.0, 0.0], [0.5, 0.1]],
        "robot_pose": [0.5, 0.1, 0.2],
        "boxes": 0,
    },
    {"action": 9, "shortest_path_pushes": True, "robot_pose": [0.7, 0.3, 1.0], "boxes": 1},
]


def test_equal_traces_and_float_noise_below_the_tolerance_agree():
    noisy = copy.deepcopy(TRACE)
    noisy[0]["waypoints"][1][0] += 1e-5
    assert trace_mismatches(noisy, TRACE) == []


def test_each_kind_of_difference_is_named():
    changed = copy.deepcopy(TRACE)
    changed[0]["action"] = 6
    changed[1]["boxes"] = 0
    changed[1]["robot_pose"][0] += 0.01
    del changed[0]["waypoints"]
    found = trace_mismatches(changed, TRACE)
    assert found == [
        "step 0: action 6 != 5",
        "step 0: waypoints only recorded",
        "step 1: boxes 0 != 1",
        "step 1: robot_pose differs by more than 0.001",
    ]
    assert trace_mismatches(TRACE[:1], TRACE) == ["1 steps replayed, 2 recorded"]
    shorter = copy.deepcopy(TRACE)
    shorter[0]["waypoints"] = shorter[0]["waypoints"][:1]
    assert trace_mismatches(shorter, TRACE) == ["step 0: waypoints shape (1, 2) != (2, 2)"]
