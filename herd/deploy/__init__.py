"""The deployment path: measured poses -> the policies' observation -> the chosen path -> velocity commands.

A `Robot` (robot.py) gives poses and takes velocities: herd's simulator (sim_robot.py, the sim-to-real
harness) is one, a ROS stack another. The loop (loop.py) mirrors each scene into a simulator env
(mirror.py) so that a policy acts exactly as it does in simulation; policies never know where their
poses come from.
"""
