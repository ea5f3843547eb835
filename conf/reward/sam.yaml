# SAM / Bench-NPIN reward (reference §7): progress of every box, no charge per metre driven.
progress: sum  # sum: 0.2 * sum of box progress; max: the box that moved most
progress_scale: 0.2  # alpha
delivery: 1.0  # per box delivered
step_distance_penalty: false
step_distance_beta: 8.0  # penalty, when on: -(alpha / beta) * robot_distance
collision: -0.25
non_movement: -0.25
non_movement_dist: 0.05  # m: less than this and ...
non_movement_turn_deg: 0.05  # ... less than this turn counts as not moving
# The distance the step penalty and the discount exponent gamma ** (d / ministep_size) charge: chord (the
# reference's sum of waypoint-to-robot chords, which undercounts diffusion paths) | odometry (driven length)
distance: chord
terminal: 0.0  # reward when the last box is delivered (an early reference experiment config used 10)
