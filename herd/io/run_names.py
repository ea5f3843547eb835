"""Run folder names: the task overrides that name a run, in one canonical spelling safe to pass back to Hydra.

`+experiment=sam env=small_empty seed=0` names `experiment-sam__env-small_empty__seed-0`: items joined by
`__`, each key and value joined by the first `-`, the `+`/`++` prefixes dropped (they compose the same
config). Every other character than letters, digits, `.`, `_` (and `-` in values) is %-escaped (`/` is
`%2F`, so a path stays one folder level), as is an `_` at either end of a key or value or beside another
`_`; so the name has no `=`, `,`, `+`, quote or bracket, and `trainer.init_qnet=runs/sam/<name>` parses
unquoted. Overrides are parsed and written back canonically (`1e-4` is `0.0001`, `true` is `True`), since
Hydra spells a multirun job's overrides differently from the single command's. A name longer than MAX_NAME
bytes keeps its first part and ends in a hash of the whole; the full overrides are in .hydra/overrides.yaml.

A name longer than SHORT_NAME bytes (a fine-tune's checkpoint path) is abbreviated instead: the
experiment, env and seed first, each key by its last part and a path by its run folder, then a hash of
the whole (`experiment-sam_finetune__env-small_empty__init_qnet-experiment-sam__seed-0-3f2a9c1e`).
`run.name=NAME` names the folder outright. The full overrides and the hash are kept in the folder
(herd.training.run_folder's run.json), so a name shared by two different runs is refused, not resumed.

The keys left out (conf/config.yaml's `exclude_keys`) are those that do not change what a run computes:
trainer.total_steps (a finished run given more steps resumes and trains on), logging, progress bars,
run.max_wall_minutes, the final evaluation's options. run.threads names the run: 1 and 2 torch threads
train bit-wise different networks (experiments/determinism); it may still change on resume (FREE_ON_RESUME).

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
SHORT_NAME = 64  # bytes: a longer name is abbreviated, with a hash of the whole
NAME_KEY = "run.name"  # an override naming the folder outright
# keys that name a run but may change when it resumes (a stalled run restarted with another thread count):
# herd.train says so in one line instead of refusing the checkpoint
FREE_ON_RESUME = ("run.threads",)
# conf/config.yaml's exclude_keys while run folders had the old spelling (`k=v,k=v`): what renamed_run matches
LEGACY_EXCLUDE_KEYS = (
    "logger", "device", "run.progress_bar", "run.max_wall_minutes", "run.threads", "eval.layouts",
    "eval.episodes", "eval.seed", "eval.videos", "eval.log_videos", "eval.baselines", "eval.overwrite",
)  # fmt: skip
_FIRST = ("experiment", "env", "seed")  # the items an abbreviated name starts with
_CHECKPOINT_PARTS = re.compile(r"^(checkpoints|best|last|step_\d+)$")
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


def _items(overrides: Iterable[str], exclude_keys: Iterable[str]) -> list[tuple[Override, str]]:
    """Each override outside `exclude_keys` (and run.name) with its canonical item `key-value`, sorted."""
    items = []
    for override in _parsed(overrides, [*exclude_keys, NAME_KEY]):
        key = ("~" if override.is_delete() else "") + override.key_or_group
        key += f"@{override.package}" if override.package else ""
        items.append((override, _escape(key, _KEY_SAFE) + KEY_SEP + _escape(_value(override), _VALUE_SAFE)))
    return sorted(items, key=lambda item: item[1])


def run_key(overrides: Iterable[str], exclude_keys: Iterable[str] = ()) -> str:
    """Every override that changes what the run computes, canonical and sorted: what names the run in full."""
    return ITEM_SEP.join(item for _, item in _items(overrides, exclude_keys))


def run_hash(overrides: Iterable[str], exclude_keys: Iterable[str] = ()) -> str:
    """A short hash of run_key: the same for the same run however its overrides were spelt."""
    return hashlib.sha1(run_key(overrides, exclude_keys).encode()).hexdigest()[:8]


def given_name(overrides: Iterable[str]) -> str | None:
    """The `run.name=...` among the overrides (escaped to the folder-safe spelling), or None."""
    for override in OverridesParser.create().parse_overrides([str(o) for o in overrides]):
        if override.key_or_group == NAME_KEY and not override.is_delete() and override.value() is not None:
            return _escape(str(override.value()), _VALUE_SAFE)
    return None


def _short_value(override: Override) -> str:
    """A value as an abbreviated name shows it: a path by its run folder (not checkpoints/best), at most 24."""
    text = _value(override)
    if "/" in text:
        parts = [p for p in text.strip("/").split("/") if p and not _CHECKPOINT_PARTS.match(p)]
        text = parts[-1] if parts else text
    return text[:24]


def _abbreviated(items: list[tuple[Override, str]], digest: str) -> str:
    first = {key: i for i, key in enumerate(_FIRST)}
    ordered = sorted(items, key=lambda item: (first.get(item[0].key_or_group, len(first)), item[1]))
    parts: list[str] = []
    budget = SHORT_NAME - len(digest) - 1
    for override, _ in ordered:
        key = override.key_or_group.rsplit(".", 1)[-1]
        part = _escape(key, _KEY_SAFE) + KEY_SEP + _escape(_short_value(override), _VALUE_SAFE)
        if len(ITEM_SEP.join([*parts, part]).encode()) > budget:
            continue  # a later, shorter item may still fit
        parts.append(part)
    return ITEM_SEP.join(parts) + f"-{digest}" if parts else digest


def run_name(overrides: Iterable[str], exclude_keys: Iterable[str] = ()) -> str:
    """The run folder's name for these task overrides (those in `exclude_keys` left out): Hydra-safe.

    `run.name=NAME` if given; else the canonical items when they fit in SHORT_NAME bytes; else an
    abbreviation ending in run_hash.
    """
    overrides = [str(o) for o in overrides]
    named = given_name(overrides)
    if named:
        return named
    items = _items(overrides, exclude_keys)
    full = ITEM_SEP.join(item for _, item in items)
    if len(full.encode()) <= SHORT_NAME:
        return full
    return _abbreviated(items, hashlib.sha1(full.encode()).hexdigest()[:8])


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


def renamed_run(path: str | Path, exclude_keys: Iterable[str] = LEGACY_EXCLUDE_KEYS) -> Path | None:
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
