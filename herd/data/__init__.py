"""Demonstrations: the record a demonstrator hands over, the stored format and the diffusion dataset.

    from herd.data import DemoDataset, DemoStorage, interpolate_path
    train = DemoDataset("data/demos", split="train")  # suffix samples: waypoints [32, 2], state [24], goal [2]

Names are imported on first use, so `herd.data.recording` (numpy only, used by the world's recorder)
does not pull in torch.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "Drive": "herd.data.recording",
    "RECORD_SPACING": "herd.data.recording",
    "HORIZON": "herd.data.interpolation",
    "interpolate_path": "herd.data.interpolation",
    "Demonstration": "herd.data.schema",
    "SCHEMA_VERSION": "herd.data.schema",
    "DatasetError": "herd.data.storage",
    "DemoStorage": "herd.data.storage",
    "DemoDataset": "herd.data.dataset",
    "split_demonstrations": "herd.data.dataset",
    "REFERENCE_MAX_TRAIN_EPISODES": "herd.data.dataset",
    "LimitsNormalizer": "herd.data.normalizer",
    "DemoNormalizer": "herd.data.normalizer",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'herd.data' has no attribute {name!r}")
