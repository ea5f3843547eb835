"""The teleoperation loop, headless: scripted pygame events (posted to the real queue, one list per tick)
drive the real world under SDL's dummy video driver; the state machine is also driven by commands."""

from __future__ import annotations

import sys
import time

import numpy as np
import pytest

pygame = pytest.importorskip("pygame")

from herd.collect import DEMONSTRATORS, collect  # noqa: E402
from herd.data import DemoStorage  # noqa: E402
from herd.data.recording import RECORD_SPACING  # noqa: E402
from herd.data.teleop import (  # noqa: E402
    BEHIND_ACTION,
    Command,
    TeleopDemonstrator,
    TeleopSession,
    TeleopSettings,
)
from herd.data.teleop_view import TeleopUnavailable  # noqa: E402
from herd.world import BoxDeliveryWorld  # noqa: E402

CFG = {"layout": "large_empty", "inactivity_cutoff": 10**9}
STEP = 0.25 * 0.2  # m per tick at `w`: 0.25 m/s for one 0.2 s control period
GAP_SLACK = 0.25 * 0.002 + 1e-9  # a record falls due within one physics step of 0.3 m


@pytest.fixture(autouse=True)
def dummy_display(monkeypatch):
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    yield
    pygame.display.quit()


def open_room(robot=(-3.0, -3.0, 0.0), world=None) -> BoxDeliveryWorld:
    """large_empty with one box far away (-3, 3): nothing but the walls in the robot's way."""
    if world is None:
        world = BoxDeliveryWorld(CFG, seed=0)
        world.reset()
    for i in reversed(range(1, world.num_boxes_left)):
        world.scene.remove_box(i)
    world.scene.set_box_pose(0, -3.0, 3.0, 0.0)
    world.scene.set_robot_pose(*robot)
    world.restore(world.snapshot())  # the world's bookkeeping on the edited scene
    return world


_KEYS = {"backspace": "K_BACKSPACE", "space": "K_SPACE", "return": "K_RETURN", "escape": "K_ESCAPE"}


def key(name: str):
    return pygame.event.Event(pygame.KEYDOWN, key=getattr(pygame, _KEYS.get(name, f"K_{name}")))


def click(pos, button: int = 1):
    return pygame.event.Event(pygame.MOUSEBUTTONDOWN, pos=pos, button=button)


def drag(pos):
    return pygame.event.Event(pygame.MOUSEMOTION, pos=pos, rel=(0, 0), buttons=(1, 0, 0))


class Script:
    """An event source: each call posts the next tick's events to pygame's queue and returns the queue.
    Past the end it closes the window, so a test can never wait for a user."""

    def __init__(self, ticks):
        self.ticks = [list(t) for t in ticks]
        self.calls = 0

    def __call__(self):
        self.calls += 1
        if not self.ticks:
            return [pygame.event.Event(pygame.QUIT)]
        for event in self.ticks.pop(0):
            pygame.event.post(event)
        return pygame.event.get()


def demonstrator(ticks, **settings) -> tuple[TeleopDemonstrator, Script]:
    script = Script(ticks)
    return TeleopDemonstrator(events=script, **{"fps": 0, **settings}), script


def test_forward_for_n_ticks_moves_and_records_every_spacing():
    world = open_room()
    n = 31  # 1.55 m: clear of a record boundary
    demo, _ = demonstrator([[key("w")], *[[]] * (n - 1), [key("q")]])
    drive = demo.drive(world, np.array([3.0, -3.0]))
    assert world.robot_pose[:2] == pytest.approx((-3.0 + STEP * n, -3.0), abs=1e-6)
    assert drive.info["ticks"] == n and drive.info["end"] == "ended" and not drive.reached
    points = drive.positions[:-1]
    assert len(points) == int(STEP * n / RECORD_SPACING) == 5  # the start itself is not recorded
    gaps = np.hypot(*np.diff(np.vstack([[-3.0, -3.0], points]), axis=0).T)
    assert np.all(gaps >= RECORD_SPACING - 1e-9) and np.all(gaps <= RECORD_SPACING + GAP_SLACK), gaps
    assert np.array_equal(drive.positions[-1], drive.goal) and np.array_equal(drive.goal, [3.0, -3.0])
    assert drive.states.shape == (6, 24)
    for xy, state in zip(points, drive.states, strict=False):  # the state recorded at that point
        assert np.allclose(state[:8].reshape(4, 2).mean(axis=0), xy, atol=1e-5)


def test_arriving_within_reach_ends_the_drive_as_reached():
    world = open_room()
    demo, script = demonstrator([[key("w")], *[[]] * 40])
    drive = demo.drive(world, np.array([-1.42, -3.0]))  # 1.58 m ahead: within 0.6 m after 0.98 m
    assert drive.reached and drive.info["end"] == "reached"
    assert drive.info["ticks"] == 20  # 1.0 m: the first tick that ends within reach
    assert np.hypot(*(world.robot_pose[:2] - drive.goal)) < 0.6
    assert drive.num_points == 4 and drive.keep()  # 3 records + the goal: a demonstration collect stores
    assert script.calls == drive.info["ticks"]


def test_backspace_discards_the_drive():
    world = open_room()
    demo, _ = demonstrator([[key("w")], [], [], [key("backspace")]])
    assert demo.drive(world, np.array([3.0, -3.0])) is None
    assert world.robot_pose[0] > -3.0  # the world keeps the motion; only the record is dropped


def test_space_gives_the_goal_behind_the_robot_and_restarts_the_record():
    world = open_room(robot=(2.0, 0.0, 0.0))
    demo, _ = demonstrator([[key("w")], *[[]] * 9, [key("space"), key("q")]])
    drive = demo.drive(world, np.array([4.0, 3.0]))
    expected = world.goal_from_action(BEHIND_ACTION)  # from the pose where Space was pressed
    assert np.array_equal(drive.goal, expected) and drive.info["goal_changes"] == 1
    behind = drive.goal - world.robot_pose[:2]
    assert behind[0] < -4.5 and abs(behind[1]) < 0.2  # about 4.7 m behind the robot, which faces +x
    assert drive.num_points == 1  # the 0.3 m point recorded for the old goal is gone


def test_a_drive_starting_at_its_goal_waits_for_the_user():
    world = open_room()
    demo, _ = demonstrator([[], [], [key("space")], [key("w")], *[[]] * 20, [key("q")]])
    drive = demo.drive(world, np.array([-3.0, -2.8]))  # already within reach: no instant empty demo
    assert drive.info["goal_changes"] == 1 and drive.info["ticks"] == 24 and drive.num_points > 1


def test_velocity_keys_follow_the_reference():
    world = open_room()
    s = TeleopSession(world, np.array([3.0, -3.0]))
    expected = {
        "forward": (0.25, 0.0),
        "left": (0.25, 0.25),
        "stop_linear": (0.0, 0.25),
        "right": (0.0, -0.25),
        "fine_left": (0.0, 0.125),
        "fine_right": (0.0, -0.125),
        "stop_turn": (0.0, 0.0),
    }
    for name, velocity in expected.items():
        s.apply(Command(name))
        assert (s.linear, s.angular) == velocity, name
    s.apply(Command("forward"))
    s.apply(Command("left"))
    for _ in range(4):
        s.tick()
    assert world.robot_pose[2] == pytest.approx(4 * 0.25 * 0.2, abs=1e-9)
    s.apply(Command("stop"))
    assert (s.linear, s.angular) == (0.0, 0.0)
    with pytest.raises(ValueError, match="unknown teleop command"):
        s.apply(Command("fly"))


def test_mouse_points_drag_spacing_undo_and_clear():
    world = open_room()
    s = TeleopSession(world, np.array([3.0, -3.0]))
    s.apply(Command("forward"))
    s.apply(Command("point", (-2.0, -3.0)))  # a click enters mouse mode and stops the robot
    assert s.mode == "mouse" and (s.linear, s.angular) == (0.0, 0.0)
    for x in np.arange(-1.9, 0.05, 0.1):
        s.apply(Command("drag", (float(x), -3.0)))
    drawn = np.array(s.drawn)
    assert np.all(np.hypot(*np.diff(drawn, axis=0).T) >= TeleopSettings().draw_spacing - 1e-9)
    s.apply(Command("point", (40.0, -3.0)))  # off the room: clipped to the wall line
    assert s.drawn[-1][0] == pytest.approx(5.0)
    n = len(s.drawn)
    s.apply(Command("undo_point"))
    assert len(s.drawn) == n - 1
    s.tick()  # mouse mode: the world waits for Enter
    assert world.robot_pose[0] == pytest.approx(-3.0)
    s.apply(Command("discard"))  # with points drawn, Backspace clears them ...
    assert s.drawn == [] and not s.done
    s.apply(Command("discard"))  # ... and with none, discards the demo
    assert s.done and s.result() is None


def test_mouse_mode_draws_a_path_and_drives_it():
    world = open_room()
    demo, _ = demonstrator([])
    demo.view.show(world, "test")  # the window's pixel <-> metre mapping, as the user sees it
    px = demo.view.to_screen
    strokes = [click(px((-2.0, -3.0)))] + [drag(px((x, -3.0))) for x in np.arange(-1.9, 1.65, 0.1)]
    demo._events = Script([[key("m")], strokes, [], [key("return")], *[[]] * 5, [key("q")]])
    drive = demo.drive(world, np.array([1.0, -3.0]))
    assert drive.info["paths"] == 1 and drive.info["ticks"] == 0
    assert drive.reached and drive.info["end"] == "reached"  # the path follower stops within 0.6 m
    assert world.robot_pose[0] > 0.3 and abs(world.robot_pose[1] + 3.0) < 0.05
    gaps = np.hypot(*np.diff(drive.positions[:-1], axis=0).T)
    assert len(gaps) >= 3 and np.all(gaps >= RECORD_SPACING - 1e-9) and np.all(gaps < RECORD_SPACING + 0.002)
    assert np.array_equal(drive.positions[-1], drive.goal)


def test_the_window_renders_the_room_goal_and_status_headless():
    world = open_room()
    demo, _ = demonstrator([])
    session = TeleopSession(world, np.array([2.0, 1.0]))
    demo.view.show(world, "test")
    session.apply(Command("point", (0.0, 0.0)))
    demo.view.draw(session)
    screen = demo.view.screen
    assert screen.get_size() == (round(440 * 1.5), round(440 * 1.5) + 44)  # 11 m at 40 px/m, zoom 1.5
    assert tuple(screen.get_at(demo.view.to_screen(session.goal)))[:3] == (0, 0, 0)  # the goal: a black dot
    assert demo.view.to_world(demo.view.to_screen((1.25, -2.5))) == pytest.approx((1.25, -2.5), abs=0.01)
    assert demo.view.to_world((10, screen.get_height() - 5)) is None  # the status lines are not the room
    demo.close()
    assert demo.view.screen is None


def test_the_loop_is_capped_at_15_hz():
    world = open_room()
    demo, _ = demonstrator([[key("w")], [], [], [], [key("q")]], fps=15)
    started = time.perf_counter()
    demo.drive(world, np.array([3.0, -3.0]))
    assert time.perf_counter() - started >= 0.9 * 4 / 15  # 4 ticks: at least 3 full periods of the cap


def test_overhead_channel_is_recorded_at_each_point():
    world = open_room()
    demo, _ = demonstrator([[key("w")], *[[]] * 13, [key("q")]], overhead=True)
    drive = demo.drive(world, np.array([3.0, -3.0]))
    assert drive.overhead.shape == (drive.num_points, 96, 96) and drive.overhead.dtype == np.uint8
    assert demo.settings["overhead"] is True


def test_collect_stores_teleop_drives_in_the_dataset_format(tmp_path, monkeypatch):
    # drive 1 reaches its goal (kept), drive 2 is discarded, drive 3 ends short of its goal (dropped)
    script = Script([[key("w")], *[[]] * 24, [key("backspace")], [key("q")]])
    real = DEMONSTRATORS["teleop"]
    monkeypatch.setitem(DEMONSTRATORS, "teleop", lambda **kw: real(events=script, **kw))

    def goals(world_cfg, checkpoint, epsilon, rng):
        def goal(world):
            open_room(world=world)
            return np.array([-1.42, -3.0])

        return goal

    result = collect(
        tmp_path / "ds",
        episodes=3,
        world_config=CFG,
        demonstrator="teleop",
        settings={"fps": 0},
        progress=False,
        goal_source_factory=goals,
    )
    assert (result.kept, result.dropped["discarded"], result.dropped["unreached"]) == (1, 1, 1)
    storage = DemoStorage.open(tmp_path / "ds")
    meta = storage.metadata(0)
    assert meta["source"] == "teleop" and meta["settings"]["forward_speed"] == 0.25 and meta["settings"]["fps"] == 0
    data = storage.read()
    assert int(data["num_points"][0]) == 4
    positions = data["path"][0].numpy()[data["mask"][0].numpy()]
    assert np.array_equal(positions[-1], [-1.42, -3.0])


def test_closing_the_window_stops_collect_keeping_what_was_stored(tmp_path, monkeypatch):
    script = Script([[key("w")], *[[]] * 24, [pygame.event.Event(pygame.QUIT)]])
    monkeypatch.setitem(DEMONSTRATORS, "teleop", lambda **kw: TeleopDemonstrator(events=script, fps=0, **kw))

    def goals(world_cfg, checkpoint, epsilon, rng):
        return lambda world: (open_room(world=world), np.array([-1.42, -3.0]))[1]

    result = collect(
        tmp_path / "ds", episodes=5, world_config=CFG, demonstrator="teleop", progress=False, goal_source_factory=goals
    )
    assert result.interrupted and result.kept == 1 and result.stored == 1


def test_without_pygame_one_error_names_the_extra(tmp_path, monkeypatch):
    monkeypatch.setitem(sys.modules, "pygame", None)  # import pygame now raises ImportError
    with pytest.raises(TeleopUnavailable, match=r"pip install -e '\.\[teleop\]'"):
        DEMONSTRATORS["teleop"](overhead=False)
    with pytest.raises(ValueError, match="teleop"):  # collect's one-line errors are ValueErrors
        collect(tmp_path / "ds", episodes=1, world_config=CFG, demonstrator="teleop", progress=False)
    assert not (tmp_path / "ds").exists()


def test_no_display_is_one_error_not_an_invisible_window(monkeypatch):
    monkeypatch.delenv("SDL_VIDEODRIVER")
    monkeypatch.setattr(pygame.display, "init", lambda: None)
    monkeypatch.setattr(pygame.display, "get_driver", lambda: "offscreen")  # SDL's fallback without a display
    with pytest.raises(TeleopUnavailable, match="needs a display"):
        TeleopDemonstrator()


def test_bad_settings_are_rejected():
    with pytest.raises(ValueError, match="unknown teleop setting"):
        TeleopDemonstrator(speed=1.0)
    with pytest.raises(ValueError, match="mode"):
        TeleopSettings(mode="joystick")
    with pytest.raises(ValueError, match="reach"):
        TeleopSettings(reach=0.0)
