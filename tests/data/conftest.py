"""Fixtures of the data tests; the fakes themselves are in data_fakes.py."""

from __future__ import annotations

import pytest
from data_fakes import FakeDemonstrator, FakeWorld, fake_goals

from herd.collect import DEMONSTRATORS


@pytest.fixture
def fake_demonstrator(monkeypatch):
    """Registers FakeDemonstrator as `fake`; returns the factory arguments used by collect()."""
    monkeypatch.setitem(DEMONSTRATORS, "fake", FakeDemonstrator)
    return {"demonstrator": "fake", "world_factory": FakeWorld, "goal_source_factory": fake_goals, "progress": False}
