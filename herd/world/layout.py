"""Room geometry and the seeded placement of robot, obstacles and boxes (HERD_REFERENCE.md §2).

One `np.random.RandomState` is consumed, per reset, in exactly the reference order so that a seed gives
the reference's layouts:

1. (mixed layouts only, our addition) `randint(2)` picks the member layout;
2. robot start: `uniform` x, y, heading;
3. obstacles: columns (`randint` count, then `uniform` x, y per try) or divider (`uniform` y per try, with
   3 more robot-start draws per resample);
4. boxes: `uniform` x, y, heading per attempt, rejection sampling without a try limit.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from herd.world.config import RECEPTACLE_SIZE, ROBOT_LENGTH, ROBOT_RADIUS, ROBOT_WIDTH

LAYOUT_NAMES = ("small_empty", "small_columns", "large_columns", "large_divider", "large_empty", "apartment")
# Training layouts: one member per reset. small_mixed is the reference's generalized training as committed
# (HERD_REFERENCE.md §17, experiments/herd_learning/reference_variants.md): the large layouts' obstacle
# rules drawn in the room of its default small_columns config, 10 x 5 m with 10 boxes (quirk 4).
MIXED_LAYOUTS = {"large_mixed": ("large_columns", "large_divider"), "small_mixed": ("large_columns", "large_divider")}
MIXED_ROOM = {"small_mixed": "small"}  # mixed layouts whose room size is fixed, whatever member is drawn

ROOM_LENGTH = 10.0
ROOM_WIDTH = {"small": 5.0, "large": 10.0}
NUM_BOXES = {"small": 10, "large": 20}
WALL_THICKNESS = 14.0

ROBOT_START_MARGIN = max(ROBOT_LENGTH, ROBOT_WIDTH)  # 0.92 m from every wall

COLUMN_SIZE = 1.0  # 1 x 1 m, axis-aligned
COLUMN_BUFFER = 0.8  # centre range: 2 * buffer + size / 2 = 2.1 m from each wall
COLUMN_MIN_DIST = 2.0
COLUMN_MAX = {"small_columns": 3, "large_columns": 8}  # randint(1, max): high exclusive
COLUMN_TRIES = 100

# The reference's later `apartment` layout (HERD_REFERENCE.md §18): a large room with furniture as static
# rectangles, centre (x, y), length along x, width along y; no corner fillets. Couch (2), TV, coffee table,
# counters (3). The robot start and the boxes are drawn clear of them (ROBOT_RADIUS; a box's clearance).
APARTMENT_FURNITURE = (
    (-0.5, -4.4, 3.0, 1.0),
    (-1.5, -3.4, 1.5, 3.0),
    (4.75, -3.0, 0.5, 2.0),
    (2.6, -2.5, 0.75, 1.5),
    (-1.5, 4.5, 7.0, 1.0),
    (-4.5, 3.0, 1.0, 2.0),
    (-2.0, 1.5, 6.0, 1.5),
)
FURNITURE_TRIES = 1000  # robot starts drawn (3 draws each) until one clears the furniture

DIVIDER_LENGTH, DIVIDER_WIDTH = 8.0, 0.5
DIVIDER_BUFFER = 3.5  # centre y range: buffer + width / 2 = 3.75 m from each wall
DIVIDER_TRIES = 100  # y draws per robot start
DIVIDER_ROBOT_RESAMPLES = 100

BOX_HALF = 0.22  # BOX_SIZE / 2: box centres stay this far from the walls
MIN_BOX_DIST = 0.62
BOX_OBSTACLE_SCALE = 1.2  # clearance = (MIN_BOX_DIST / 2 + obstacle width / 2) * 1.2
BOX_MAX_ATTEMPTS = 1_000_000  # the reference has no limit; this only turns a hang into an error

_S, _C = math.sin(math.radians(22.5)), math.cos(math.radians(22.5))
# Chamfered 1 m corner fillet in its local frame, corner at the origin, fanned from (0,0) into 3 triangles.
FILLET_LOCAL = np.array([(0.0, 0.0), (0.0, -1.0), (0.5 * _S, -1 + 0.5 * _C), (1 - 0.5 * _C, -0.5 * _S), (1.0, 0.0)])
_FILLET_TRIANGLES = np.stack([FILLET_LOCAL[[0, 1, 2]], FILLET_LOCAL[[0, 2, 3]], FILLET_LOCAL[[0, 3, 4]]])


@dataclass
class Layout:
    """One sampled room: static geometry plus robot start and box placement."""

    name: str  # concrete layout (never 'large_mixed')
    room_length: float  # L, x extent
    room_width: float  # W, y extent
    num_boxes: int
    receptacle: np.ndarray  # (4,2): (-,-), (-,+), (+,+), (+,-) as in the reference's low-dim state
    receptacle_center: np.ndarray  # (2,)
    walls: list[np.ndarray]  # left, right, bottom, top; (4,2) each, outside the room
    columns: list[np.ndarray]  # (4,2) each
    divider: np.ndarray | None  # (4,2)
    corners: list[np.ndarray]  # fillet triangles (3,2): room corners first, then the divider's two fillets
    robot_start: np.ndarray  # (3,) x, y, heading
    box_centers: np.ndarray  # (n,2)
    box_headings: np.ndarray  # (n,) drawn but unused: boxes start axis-aligned (reference quirk 2)

    @property
    def static_polygons(self) -> list[np.ndarray]:
        """Everything that blocks (not the receptacle), for rasterising and physics."""
        divider = [] if self.divider is None else [self.divider]
        return [*self.walls, *self.columns, *divider, *self.corners]


def resolve_layout_name(name: str, rng: np.random.RandomState) -> str:
    """Map a mixed layout to one member (one `randint` draw); concrete names pass unchanged, no draw.

    The reference drew the member with Python's `random.choice`; we use the layout RNG so a seed fixes it.
    """
    if name in MIXED_LAYOUTS:
        members = MIXED_LAYOUTS[name]
        return members[int(rng.randint(len(members)))]
    if name in LAYOUT_NAMES:
        return name
    valid = (*LAYOUT_NAMES, *MIXED_LAYOUTS)
    raise ValueError(f"unknown layout {name!r}; valid layouts: {', '.join(valid)}")


def sample_layout(name: str, rng: np.random.RandomState) -> Layout:
    """Draw one room for layout `name` (concrete or mixed) from `rng`, in the reference draw order.

    Room size and box count follow the layout drawn for this reset (fix of reference quirk 4), except in a
    mixed layout of MIXED_ROOM, whose room is fixed (the quirk itself, as the reference's code runs).
    """
    if not isinstance(rng, np.random.RandomState):
        raise ValueError(f"rng must be a numpy.random.RandomState, got {type(rng).__name__}")
    fixed_room = MIXED_ROOM.get(name)
    name = resolve_layout_name(name, rng)
    size = fixed_room or ("small" if name.startswith("small") else "large")
    length, width = ROOM_LENGTH, ROOM_WIDTH[size]

    receptacle_center = np.array([length / 2 - RECEPTACLE_SIZE / 2, width / 2 - RECEPTACLE_SIZE / 2])
    robot_start = _sample_robot_start(rng, length, width)
    furniture = APARTMENT_FURNITURE if name == "apartment" else ()
    for _ in range(FURNITURE_TRIES if furniture else 0):
        if _rect_distance(robot_start[:2], furniture) > ROBOT_RADIUS:
            break
        robot_start = _sample_robot_start(rng, length, width)
    columns_xy: list[tuple[float, float]] = []
    divider_y: float | None = None
    if name in COLUMN_MAX:
        columns_xy = _sample_columns(rng, COLUMN_MAX[name], length, width, receptacle_center, robot_start)
    elif name == "large_divider":
        divider_y, robot_start = _sample_divider(rng, length, width, robot_start)
    box_centers, box_headings = _sample_boxes(
        rng, NUM_BOXES[size], length, width, receptacle_center, columns_xy, divider_y, furniture
    )

    h = RECEPTACLE_SIZE / 2
    receptacle = receptacle_center + np.array([(-h, -h), (-h, h), (h, h), (h, -h)])
    t = WALL_THICKNESS
    walls = [
        _rect(-length / 2 - t / 2, 0.0, t, width),
        _rect(length / 2 + t / 2, 0.0, t, width),
        _rect(0.0, -width / 2 - t / 2, length + 2 * t, t),
        _rect(0.0, width / 2 + t / 2, length + 2 * t, t),
    ]
    columns = [_rect(x, y, COLUMN_SIZE, COLUMN_SIZE) for x, y in columns_xy]
    columns += [_rect(*rect) for rect in furniture]

    # Room corners TL, TR, BR, BL rotated by -i*90 deg; TR (i=1) holds the receptacle and gets none.
    # With the usual counter-clockwise rotation this convention puts each fillet inside its corner.
    room_corners = [
        (-length / 2, width / 2),
        (length / 2, width / 2),
        (length / 2, -width / 2),
        (-length / 2, -width / 2),
    ]
    corners = []
    for i, position in enumerate(room_corners):
        if i != 1 and not furniture:  # the apartment has no fillets
            corners.extend(_fillet(position, -i * math.pi / 2))
    divider = None
    if divider_y is not None:
        divider = _rect(length / 2 - DIVIDER_LENGTH / 2, divider_y, DIVIDER_LENGTH, DIVIDER_WIDTH)
        # Fillets where the divider meets the right wall: below it (-90 deg) and above it (180 deg).
        corners.extend(_fillet((length / 2, divider_y - DIVIDER_WIDTH / 2), -math.pi / 2))
        corners.extend(_fillet((length / 2, divider_y + DIVIDER_WIDTH / 2), math.pi))

    return Layout(
        name=name,
        room_length=length,
        room_width=width,
        num_boxes=NUM_BOXES[size],
        receptacle=receptacle,
        receptacle_center=receptacle_center,
        walls=walls,
        columns=columns,
        divider=divider,
        corners=corners,
        robot_start=robot_start,
        box_centers=box_centers,
        box_headings=box_headings,
    )


def _sample_robot_start(rng: np.random.RandomState, length: float, width: float) -> np.ndarray:
    """Draws 3: x, y (0.92 m clear of the walls), heading in [0, 2pi)."""
    m = ROBOT_START_MARGIN
    x = rng.uniform(-length / 2 + m, length / 2 - m)
    y = rng.uniform(-width / 2 + m, width / 2 - m)
    heading = rng.uniform(0, 2 * np.pi)
    return np.array([x, y, heading])


def _sample_columns(
    rng: np.random.RandomState,
    max_columns: int,
    length: float,
    width: float,
    receptacle_center: np.ndarray,
    robot_start: np.ndarray,
) -> list[tuple[float, float]]:
    """Draws 1 (count) + 2 per try (x, y); a column near the receptacle or robot is dropped, not retried."""
    count = int(rng.randint(1, max_columns))
    margin = 2 * COLUMN_BUFFER + COLUMN_SIZE / 2  # 2.1 m
    receptacle_clearance = COLUMN_MIN_DIST / 2 + RECEPTACLE_SIZE / 2  # 1.75 m
    robot_clearance = COLUMN_MIN_DIST / 2 + ROBOT_RADIUS  # 1.659 m
    rx, ry = receptacle_center
    sx, sy = robot_start[0], robot_start[1]
    placed: list[tuple[float, float]] = []
    for _ in range(count):
        for _ in range(COLUMN_TRIES):
            x = rng.uniform(-length / 2 + margin, length / 2 - margin)
            y = rng.uniform(-width / 2 + margin, width / 2 - margin)
            # Reference quirk 3: these two checks end this column's tries (`break`), dropping it.
            if math.hypot(x - rx, y - ry) <= receptacle_clearance:
                break
            if math.hypot(x - sx, y - sy) <= robot_clearance:
                break
            # Too close to an earlier column: try again (up to COLUMN_TRIES, then the column is dropped).
            if any(math.hypot(x - px, y - py) <= COLUMN_MIN_DIST for px, py in placed):
                continue
            placed.append((x, y))
            break
    return placed


def _sample_divider(
    rng: np.random.RandomState, length: float, width: float, robot_start: np.ndarray
) -> tuple[float | None, np.ndarray]:
    """Draws 1 per try (y) and 3 per robot resample; returns (divider centre y or None, robot start).

    Literal reading of the reference loop: up to 100 robot starts; for each, up to 100 y draws rejected
    while the divider *centre* is within 3 * r_robot of the robot start. After 100 rejections the robot
    start is resampled (also after the last round, so the robot is moved even when no divider results).
    If all rounds fail the room has no divider. Only the centre is checked (quirk 3): the robot may start
    overlapping the divider.
    """
    x = length / 2 - DIVIDER_LENGTH / 2
    margin = DIVIDER_BUFFER + DIVIDER_WIDTH / 2  # 3.75 m
    for _ in range(DIVIDER_ROBOT_RESAMPLES):
        for _ in range(DIVIDER_TRIES):
            y = rng.uniform(-width / 2 + margin, width / 2 - margin)
            if math.hypot(x - robot_start[0], y - robot_start[1]) > 3 * ROBOT_RADIUS:
                return y, robot_start
        robot_start = _sample_robot_start(rng, length, width)
    return None, robot_start


def _sample_boxes(
    rng: np.random.RandomState,
    num_boxes: int,
    length: float,
    width: float,
    receptacle_center: np.ndarray,
    columns_xy: list[tuple[float, float]],
    divider_y: float | None,
    furniture: tuple[tuple[float, float, float, float], ...] = (),
) -> tuple[np.ndarray, np.ndarray]:
    """Draws 3 per attempt (x, y, heading); rejection against receptacle, columns, divider band, furniture, boxes.

    As in the reference, walls, corner fillets and the robot start are not checked (settling resolves it).
    """
    obstacles = [(float(receptacle_center[0]), float(receptacle_center[1]), RECEPTACLE_SIZE)]
    obstacles += [(x, y, COLUMN_SIZE) for x, y in columns_xy]
    clearances = [(x, y, (MIN_BOX_DIST / 2 + w / 2) * BOX_OBSTACLE_SCALE) for x, y, w in obstacles]
    divider_band = (MIN_BOX_DIST / 2 + DIVIDER_WIDTH / 2) * BOX_OBSTACLE_SCALE  # 0.672 m, any x
    lo_x, hi_x = -length / 2 + BOX_HALF, length / 2 - BOX_HALF
    lo_y, hi_y = -width / 2 + BOX_HALF, width / 2 - BOX_HALF
    boxes: list[tuple[float, float, float]] = []
    for _ in range(BOX_MAX_ATTEMPTS):
        if len(boxes) == num_boxes:
            break
        x = rng.uniform(lo_x, hi_x)
        y = rng.uniform(lo_y, hi_y)
        heading = rng.uniform(0, 2 * np.pi)
        if divider_y is not None and abs(y - divider_y) <= divider_band:
            continue
        if any(math.hypot(x - ox, y - oy) <= c for ox, oy, c in clearances):
            continue
        if furniture and _rect_distance((x, y), furniture) <= MIN_BOX_DIST / 2 * BOX_OBSTACLE_SCALE:
            continue
        if any(math.hypot(x - bx, y - by) <= MIN_BOX_DIST for bx, by, _ in boxes):
            continue
        boxes.append((x, y, heading))
    if len(boxes) < num_boxes:
        raise RuntimeError(f"could not place {num_boxes} boxes in {BOX_MAX_ATTEMPTS} attempts")
    arr = np.array(boxes, dtype=np.float64).reshape(num_boxes, 3)
    return arr[:, :2].copy(), arr[:, 2].copy()


def _rect_distance(xy, rects) -> float:
    """Distance from a point to the nearest of axis-aligned rectangles (cx, cy, length, width); 0 inside."""
    x, y = float(xy[0]), float(xy[1])
    return min(math.hypot(max(abs(x - cx) - hl / 2, 0.0), max(abs(y - cy) - hw / 2, 0.0)) for cx, cy, hl, hw in rects)


def _rect(cx: float, cy: float, length: float, width: float) -> np.ndarray:
    """Axis-aligned rectangle, counter-clockwise from (-,-) as the reference builds it."""
    hl, hw = length / 2, width / 2
    return np.array([(cx - hl, cy - hw), (cx + hl, cy - hw), (cx + hl, cy + hw), (cx - hl, cy + hw)])


def _fillet(position: tuple[float, float], angle: float) -> list[np.ndarray]:
    """The 3 fillet triangles rotated counter-clockwise by `angle` and moved to `position`."""
    c, s = math.cos(angle), math.sin(angle)
    # Snap the rotation to exact values at multiples of 90 deg so vertices land exactly on the walls.
    c, s = round(c, 12) + 0.0, round(s, 12) + 0.0
    rot = np.array([[c, -s], [s, c]])
    return [tri @ rot.T + np.asarray(position, dtype=np.float64) for tri in _FILLET_TRIANGLES]
