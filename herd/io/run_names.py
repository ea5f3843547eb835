"""Run folder names: the task overrides that name a run, in one canonical spelling safe to pass back to Hydra.

`+experiment=sam env=small_empty seed=0` names `experiment-sam__env-small_empty__seed-0`: items joined by
`__`, each key and value joined by the first `-`, the `+`/`++` prefixes dropped (they compose the same
config). Every other character than letters, digits, `.`, `_` (and `-` in values) is %-escaped (`/` is
`%2F`, so a path stays one folder level), as is an `_` at either end of a key or value or beside another
`_`; so the name has no `=`, `,`, `+`, quote or bracket, and `trainer.init_qnet=runs/sam/<name>` parses
unquoted. Overrides are parsed and written back canonically (`1e-4` is `0.0001`, `true` is `True`), since
Hydra spells a multirun job's overrides differently from the single command's. A name longer than MAX_NAME
bytes keeps its first part and ends in a hash of the whole; the full overrides are in .hydra/overrides.yaml.

Folders named before (`+experiment=sam,env=small_empty`, `legacy_run_name`) stay readable: herd.train
resumes them (herd.training.run_folder) and `renamed_run` finds the current folder an old-style path names.
"""

from __future__ import annotations

import hashlib
import re
import string
from collections.abc import Iterable
from pathlib import Path

import yaml
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import Override, OverrideType
from hydra.errors import OverrideParseException

MAX_NAME = 200  # bytes (file systems allow 255)
ITEM_SEP, KEY_SEP = "__", "-"
_KEY_SAFE = frozenset(string.ascii_letters + string.digits + "._@")
_VALUE_SAFE = frozenset(string.ascii_letters + string.digits + "._-")
_LONE_UNDERSCORE = re.compile(r"(?<![^_])_|_(?![^_])")  # an `_` at an end or beside another `_`
_PREFIX = {OverrideType.ADD: "+", OverrideType.FORCE_ADD: "++", OverrideType.DEL: "~", OverrideType.CHANGE: ""}


def _parsed(overrides: Iterable[str], exclude_keys: Iterable[str]) -> list[Override]:
    excluded = set(exclude_keys)
    parsed = OverridesParser.create().parse_overrides([str(o) for o in overrides])
    return [o for o in parsed if o.key_or_group not in excluded]


def _value(override: Override) -> str:
    return "" if override.is_delete() and override.value() is None else override.get_value_element_as_str()


def _escape(text: str, safe: frozenset[str]) -> str:
    out = "".join(c if c in safe else "".join(f"%{b:02X}" for b in c.encode()) for c in text)
    return _LONE_UNDERSCORE.sub("%5F", out)


def _shorten(name: str) -> str:
    if len(name.encode()) <= MAX_NAME:
        return name
    digest = hashlib.sha1(name.encode()).hexdigest()[:12]
    return name.encode()[: MAX_NAME - 16].decode(errors="ignore") + f"...-{digest}"


def run_name(overrides: Iterable[str], exclude_keys: Iterable[str] = ()) -> str:
    """The run folder's name for these task overrides (those in `exclude_keys` left out): Hydra-safe, sorted."""
    items = []
    for override in _parsed(overrides, exclude_keys):
        key = ("~" if override.is_delete() else "") + override.key_or_group
        key += f"@{override.package}" if override.package else ""
        items.append(_escape(key, _KEY_SAFE) + KEY_SEP + _escape(_value(override), _VALUE_SAFE))
    return _shorten(ITEM_SEP.join(sorted(items)))


def legacy_run_name(overrides: Iterable[str], exclude_keys: Iterable[str] = ()) -> str:
    """The name the same overrides had before: `k=v` items joined by commas, `/` as `%2F` (read, never made)."""
    items = []
    for override in _parsed(overrides, exclude_keys):
        key = _PREFIX[override.type] + override.key_or_group + (f"@{override.package}" if override.package else "")
        items.append(f"{key}={_value(override)}".replace("/", "%2F"))
    return _shorten(",".join(sorted(items)))


def is_legacy_name(name: str) -> bool:
    """Whether a folder name is in the old spelling (it holds `=`, which the current one never does)."""
    return "=" in name


def renamed_run(path: str | Path, exclude_keys: Iterable[str] = ()) -> Path | None:
    """The path an old-style path names, where that run's folder has the current name; None if none has.

    Why: a path written before the rename (a config default, a script, the old README) still finds the run
    when it was trained since. The run is recognised by its own .hydra/overrides.yaml, so nothing is guessed.
    """
    parts = Path(path).parts
    for i, part in enumerate(parts):
        if not is_legacy_name(part):
            continue
        parent = Path(*parts[:i]) if i else Path(".")
        if not parent.is_dir():
            return None
        for sibling in sorted(parent.iterdir()):
            overrides_yaml = sibling / ".hydra" / "overrides.yaml"
            if sibling.is_symlink() or is_legacy_name(sibling.name) or not overrides_yaml.is_file():
                continue
            try:
                overrides = yaml.safe_load(overrides_yaml.read_text()) or []
                if legacy_run_name(overrides, exclude_keys) == part:
                    return sibling.joinpath(*parts[i + 1 :])
            except (OSError, yaml.YAMLError, OverrideParseException, TypeError):  # not a run of ours
                continue
        return None
    return None
