"""World settings: the reference constants (HERD_REFERENCE.md) as typed, overridable dataclasses."""

from __future__ import annotations

from dataclasses import dataclass, field, fields

# Map resolution (reference §4): 96 px cover 10 m.
LOCAL_MAP_PIXELS = 96
LOCAL_MAP_WIDTH_M = 10.0
PX_PER_M = LOCAL_MAP_PIXELS / LOCAL_MAP_WIDTH_M  # 9.6
NUM_ACTIONS = LOCAL_MAP_PIXELS * LOCAL_MAP_PIXELS  # 9216

# Robot (reference §3), body frame: x forward, y left.
ROBOT_MAIN_POLY = ((-0.285, -0.35), (0.285, -0.35), (0.285, 0.35), (-0.285, 0.35))
ROBOT_BUMPER_POLY = ((0.31, -0.53), (0.20, -0.39), (0.20, 0.39), (0.31, 0.53))
ROBOT_WHEEL_X = (0.09, 0.24)
ROBOT_WHEEL_Y = (0.35, 0.39)
ROBOT_FOOTPRINT = ((0.30, -0.53), (-0.30, -0.39), (-0.30, 0.39), (0.30, 0.53))
ROBOT_LENGTH, ROBOT_WIDTH = 0.6, 0.92
ROBOT_RADIUS = (ROBOT_LENGTH**2 + ROBOT_WIDTH**2) ** 0.5 / 2 * 1.2  # 0.65902 m
ROBOT_HALF_WIDTH = max(ROBOT_LENGTH, ROBOT_WIDTH) / 2  # 0.46 m

BOX_SIZE = 0.44
RECEPTACLE_SIZE = 1.5
COLLISION_FLAGS = ("last", "any")
STOP_RULES = ("main", "paper")


@dataclass
class PhysicsConfig:
    """pymunk settings (reference §1) and how the step loop is run."""

    dt: float = 0.002  # seconds per physics step (reference: controller dt 0.2 / 100 steps)
    iterations: int = 10
    reset_settle_steps: int = 1000  # 2 s of settling after objects are created
    # Skip pymunk while the robot provably touches nothing: its path is bit-identical, resting boxes miss
    # sub-millimetre solver corrections (experiments/free_motion/); false steps pymunk every time.
    skip_free_motion: bool = True
    # Which contacts raise the step's collision flag. "last" (reference): cleared at the start of the
    # step, then every robot-static contact call overwrites it with "penetrating?", settling included, and
    # the step reports the value left by the last call. "any": true if the main body penetrated a static
    # obstacle at any physics step of path following (herd's earlier rule; flags about twice as often).
    collision_flag: str = "last"

    def __post_init__(self) -> None:
        if self.collision_flag not in COLLISION_FLAGS:
            raise ValueError(f"physics.collision_flag must be one of {COLLISION_FLAGS}, got {self.collision_flag!r}")


@dataclass
class ControllerConfig:
    """Rotate-then-translate path follower (reference §6.2)."""

    turn_step_deg: float = 15.0
    waypoint_moving_threshold: float = 0.6
    waypoint_turning_threshold_deg: float = 10.0
    not_moving_threshold: float = 0.005  # settling ends when nothing moves more than this per physics step (m)
    step_limit: int = 10000  # physics steps per path, at the reference dt (scaled by 0.002/dt)
    target_speed: float = 0.3
    speed_gain: float = 2.0  # applied velocity = 2 * 0.3 = 0.6 m/s
    turn_gain: float = 3.0  # applied omega = 3 * wrap(err) / 0.2
    control_dt: float = 0.2
    # fix (docs/world.md, deviations): wrap the arrival heading test at +-pi; false is the reference's test
    # (the heading is wrapped into [-pi, pi), the difference to the waypoint heading is not)
    wrap_heading_test: bool = True
    # "main": stop when the robot is blocked (moved < 1 mm in a physics step after turning) while its main
    # body touches a static obstacle (reference main). "paper": also stop at any such contact more than
    # 5 cm from the previous waypoint (the paper-era code's rule whenever the diffusion low level is off;
    # the paper's SAM and no-diffusion numbers were produced with it).
    stop_rule: str = "main"

    def __post_init__(self) -> None:
        if self.stop_rule not in STOP_RULES:
            raise ValueError(f"controller.stop_rule must be one of {STOP_RULES}, got {self.stop_rule!r}")


@dataclass
class RewardConfig:
    """Reward terms (reference §7); `progress` is 'sum' (SAM) or 'max' (HeRD)."""

    progress: str = "sum"
    progress_scale: float = 0.2  # alpha
    delivery: float = 1.0
    step_distance_penalty: bool = False
    step_distance_beta: float = 8.0  # penalty = -(alpha / beta) * robot_distance
    collision: float = -0.25
    non_movement: float = -0.25
    non_movement_dist: float = 0.05
    non_movement_turn_deg: float = 0.05
    # Which robot distance the step penalty and the discount exponent charge: the reference's sum of
    # waypoint chords (undercounts diffusion paths, HERD_REFERENCE.md §17) or the integrated odometry.
    distance: str = "chord"
    terminal: float = 0.0  # added when the last box is delivered (an early reference config used 10)

    def __post_init__(self) -> None:
        if self.progress not in ("sum", "max"):
            raise ValueError(f"reward.progress must be 'sum' or 'max', got {self.progress!r}")
        if self.distance not in ("chord", "odometry"):
            raise ValueError(f"reward.distance must be 'chord' or 'odometry', got {self.distance!r}")


@dataclass
class WorldConfig:
    """Everything a BoxDeliveryWorld needs; build from a dict with `WorldConfig.from_dict`."""

    layout: str = "small_empty"
    inactivity_cutoff: int = 100  # steps without a delivery that end the episode
    # The reference ends an inactive episode with terminated = truncated = True (no bootstrap in the
    # DQN target); false reports it as a plain truncation.
    inactivity_is_terminal: bool = True
    ministep_size: float = 2.5
    # The reference's policies read the robot pose rounded to this many decimals (`info`) and plan the
    # spatial action's path from it; None plans from the exact pose.
    action_pose_decimals: int | None = 2
    # Given paths (env low_level diffusion|herd) go through the feasibility pipeline (herd/world/
    # feasibility.py, reference §10) before the world follows them: waypoint 0 moved to the robot, blocked
    # waypoints projected, 0.3 m pruning, blocked segments repaired. False executes them raw (ablations, tests).
    # world.step(path=...) itself always follows the path it is given.
    feasibility: bool = True
    physics: PhysicsConfig = field(default_factory=PhysicsConfig)
    controller: ControllerConfig = field(default_factory=ControllerConfig)
    reward: RewardConfig = field(default_factory=RewardConfig)

    def __post_init__(self) -> None:
        if not isinstance(self.feasibility, bool):
            raise ValueError(f"feasibility must be true or false, got {self.feasibility!r}")

    @classmethod
    def from_dict(cls, data: dict | None = None, **overrides) -> WorldConfig:
        """Build from a (Hydra) mapping; unknown keys raise one clear error."""
        data = {**(data or {}), **overrides}
        return _build(cls, data, "world")


def _build(cls, data: dict, where: str):
    known = {f.name: f for f in fields(cls)}
    unknown = sorted(set(data) - set(known))
    if unknown:
        raise ValueError(f"unknown {where} option(s) {unknown}; known: {sorted(known)}")
    kwargs = {}
    for name, value in data.items():
        sub = {"physics": PhysicsConfig, "controller": ControllerConfig, "reward": RewardConfig}.get(name)
        if sub is not None and isinstance(value, dict):
            value = _build(sub, dict(value), f"{where}.{name}")
        kwargs[name] = value
    return cls(**kwargs)
