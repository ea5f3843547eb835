"""The run folder's name: the task overrides that name a run, in one canonical spelling.

Hydra's own `override_dirname` keeps a single command's overrides as typed but rewrites a multirun
job's into canonical form (`trainer.lr=1e-4` becomes `trainer.lr=0.0001`, `true` becomes `True`), so
the same run would land in two folders. Here every override is parsed and written back canonically in
both modes, and the `/` of path values is escaped (`%2F`), so a path stays one folder level. A name
longer than MAX_NAME characters keeps its first part and ends in a hash of the whole (file systems
allow 255 bytes); the full overrides are in the run's .hydra/overrides.yaml.
conf/config.yaml's hydra.run.dir and hydra.sweep.subdir use it as ${herd_run_name:...}.
"""

from __future__ import annotations

import hashlib
from collections.abc import Iterable

from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import OverrideType
from omegaconf import OmegaConf

MAX_NAME = 200
_PREFIX = {OverrideType.ADD: "+", OverrideType.FORCE_ADD: "++", OverrideType.DEL: "~", OverrideType.CHANGE: ""}


def run_name(overrides: Iterable[str], exclude_keys: Iterable[str] = ()) -> str:
    """`k=v` items of the overrides not in `exclude_keys`, canonical and sorted, joined by commas."""
    excluded = set(exclude_keys)
    items = []
    for override in OverridesParser.create().parse_overrides([str(o) for o in overrides]):
        if override.key_or_group in excluded:
            continue
        key = _PREFIX[override.type] + override.key_or_group + (f"@{override.package}" if override.package else "")
        value = "" if override.is_delete() and override.value() is None else override.get_value_element_as_str()
        items.append(f"{key}={value}".replace("/", "%2F"))
    name = ",".join(sorted(items))
    if len(name.encode()) <= MAX_NAME:
        return name
    digest = hashlib.sha1(name.encode()).hexdigest()[:12]
    return name.encode()[: MAX_NAME - 16].decode(errors="ignore") + f"...-{digest}"


def register() -> None:
    OmegaConf.register_new_resolver("herd_run_name", run_name, replace=True)
