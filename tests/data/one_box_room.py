"""A large_empty room reduced to one box at a chosen place, the robot at a chosen pose (imported as
`one_box_room`: tests/ has no packages), for demonstrator tests that need one box in a known spot."""

from __future__ import annotations

from herd.world import BoxDeliveryWorld

CFG = {"layout": "large_empty", "inactivity_cutoff": 10**9}


def one_box_room(robot: tuple[float, float, float], box: tuple[float, float]) -> BoxDeliveryWorld:
    world = BoxDeliveryWorld(CFG, seed=0)
    world.reset()
    for i in reversed(range(1, world.num_boxes_left)):
        world.scene.remove_box(i)
    world.scene.set_box_pose(0, box[0], box[1], 0.0)
    world.scene.set_robot_pose(*robot)
    world.restore(world.snapshot())  # settle the bookkeeping (box distances, observation) on the new scene
    return world
