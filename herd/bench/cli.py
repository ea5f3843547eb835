"""What the benchmark CLIs share: the report, one JSON line or a readable one (--threads: herd.io.threads)."""

from __future__ import annotations

import json
import os
import platform
from collections.abc import Sequence
from typing import Any


def machine() -> dict[str, Any]:
    """The CPU and torch a record was measured with (figures differ between machines)."""
    import torch

    model = platform.processor()
    try:
        with open("/proc/cpuinfo") as info:
            lines = info.read().splitlines()
        for line in lines:
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": model, "cores": os.cpu_count(), "torch": torch.__version__}


def print_record(record: dict[str, Any], as_json: bool, keys: Sequence[str]) -> None:
    """One JSON line (with the machine), or `keys` as `name value` lines."""
    if as_json:
        print(json.dumps({**record, **machine()}))
        return
    for key in keys:
        value = record.get(key)
        print(f"{key:>20} {value:.2f}" if isinstance(value, float) else f"{key:>20} {value}")
