"""A fixed scripted pusher: line up behind the box nearest the receptacle, then push it along its path.

Deterministic given the world state, so it serves as the fixed policy of physics-fidelity comparisons
(same task statistics at two physics step sizes) and as a sanity baseline that does deliver boxes.
"""

from __future__ import annotations

import numpy as np

from herd.world.world import BoxDeliveryWorld

STANDOFF = 0.9  # m behind the box centre where a push starts (bumper 0.31 + half box 0.22 + margin)
ALIGN_COS = np.cos(np.radians(25))  # robot->box direction must be this close to the push direction
PUSH_LENGTH = 1.5  # m pushed per decision step at most


class GreedyPusher:
    """path = policy(world): a waypoint path for `world.step(path=...)`."""

    def __call__(self, world: BoxDeliveryWorld) -> np.ndarray:
        boxes = world.scene.box_centers()
        robot = world.robot_pose[:2]
        planner = world.planner
        dists = np.array([planner.receptacle_distance(b) for b in boxes])
        box = boxes[int(np.argmin(dists))]
        route = planner.path_to_root(planner.receptacle_field, box, world.layout.receptacle_center)
        toward = route[-2] - box  # the route runs receptacle -> box; its last-but-one point leads home
        u = toward / max(np.linalg.norm(toward), 1e-9)
        target = box + u * min(PUSH_LENGTH, np.linalg.norm(toward) + 0.3)
        offset = box - robot
        dist = np.linalg.norm(offset)
        if dist < STANDOFF + 0.4 and offset @ u > ALIGN_COS * dist:
            return planner.shortest_path(robot, target, True)  # lined up: push (around statics if needed)
        # the push start, moved into free space so the robot never aims at a wall (boxes near walls)
        approach = planner.shortest_path(robot, planner.nearest_free_world(box - u * STANDOFF), True)
        return np.vstack([approach, target[None]])  # line up behind the box, then push
