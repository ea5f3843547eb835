# World and env options shared by every layout; each conf/env/<layout>.yaml starts from these.
# Fields of herd/world/config.py (WorldConfig, PhysicsConfig, ControllerConfig); the reward terms live in
# the `reward` group. Override from the command line, e.g. `env.physics.dt=0.01 env.controller.stop_rule=paper`.
layout: small_empty
low_level: spfa  # how the chosen pixel is executed: spfa (shortest path) | diffusion (given path) | herd
from_pixels: false  # add a `pixels` RGB frame to every observation (for videos); costs a render per step
inactivity_cutoff: 100  # steps without a delivery that end the episode
inactivity_is_terminal: true  # reference: such an episode ends with terminated = truncated = true
ministep_size: 2.5  # metres per discount step: gamma ** (robot_distance / ministep_size)
action_pose_decimals: 2  # reference: a spatial action is planned from the pose rounded to 2 decimals; null: exact
feasibility: true  # diffusion|herd: make given paths feasible (waypoint 0 at the robot, project, prune 0.3 m, repair); false: raw
physics:
  dt: 0.002  # seconds per pymunk step (reference)
  iterations: 10
  reset_settle_steps: 1000  # physics steps of settling after a reset, at the reference dt
  skip_free_motion: true  # integrate the robot without pymunk while it touches nothing (experiments/free_motion)
  collision_flag: last  # reference: the value left by the step's last robot-static contact call; any: OR over the path
controller:  # rotate-then-translate path follower (reference §6.2)
  turn_step_deg: 15.0
  waypoint_moving_threshold: 0.6
  waypoint_turning_threshold_deg: 10.0
  not_moving_threshold: 0.005
  step_limit: 10000  # physics steps per path, at the reference dt
  target_speed: 0.3
  speed_gain: 2.0
  turn_gain: 3.0
  control_dt: 0.2
  wrap_heading_test: true  # fix: wrap the arrival heading test at +-pi (false: the reference's unwrapped difference)
  stop_rule: main  # main: stop when blocked at a wall; paper: also at any wall contact > 5 cm from the last waypoint
