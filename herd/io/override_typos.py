"""Command-line overrides that name no key or no option, caught before Hydra answers with the wrong fix.

For `trainer.totl_steps=5` Hydra says "To append to your config use +trainer.totl_steps=5", which would
add a key no code reads; for `+experiment=sma` it prints a dozen lines listing the private `_herd_base`
and no suggestion; for `hydra/launcher=joblib` without the `sweep` extra it cannot find the launcher and
does not say why. `unknown_options` checks each group override (every value of a sweep) against the
group's files, and the launchers against what is installed; `unknown_keys` composes the config as the
command would (sweeps at their first value, `hydra.*` left to Hydra) and names the closest valid keys.
Each returns one line; `exit_on_override_typos` is what the Hydra CLIs (herd.train, herd.collect) call
first. Anything else that fails is left to Hydra, which reports it as before.
"""

from __future__ import annotations

import difflib
import importlib.util
import re
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

CONF = Path(__file__).resolve().parents[2] / "conf"  # <repo>/herd/io/override_typos.py
_COULD_NOT = re.compile(r"^Could not override '([^']+)'")  # an override of the command line, not of a config file
SWEEP_EXTRA = "pip install -e '.[sweep]'"
# hydra/launcher=NAME options that a plugin of the `sweep` extra provides, and that plugin's module
PLUGIN_LAUNCHERS = {
    "joblib": "hydra_plugins.hydra_joblib_launcher",
    "submitit_local": "hydra_plugins.hydra_submitit_launcher",
    "submitit_slurm": "hydra_plugins.hydra_submitit_launcher",
}


def installed(module: str) -> bool:
    """Whether `module` can be imported, without importing it. False too when a parent package is missing:
    find_spec of a dotted name imports the parent and raises when that is absent (no hydra_plugins)."""
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


def public_options(group: Path) -> list[str]:
    """A config group's options, without the private ones (`_world`, `_herd_base`: parts others include)."""
    return sorted(p.stem for p in group.glob("*.yaml") if not p.stem.startswith("_"))


def launcher_plugin(name: str, config_dir: Path = CONF) -> str | None:
    """The plugin launcher `hydra/launcher=name` runs on: itself, the one a preset of conf/hydra/launcher/
    builds on (`local` on submitit_local), or None (Hydra's basic launcher, or no launcher of that name)."""
    if name in PLUGIN_LAUNCHERS:
        return name
    preset = config_dir / "hydra" / "launcher" / f"{name}.yaml"
    if preset.is_file():
        import yaml

        for entry in yaml.safe_load(preset.read_text()).get("defaults") or []:
            if isinstance(entry, str) and entry in PLUGIN_LAUNCHERS:
                return entry
    return None


def launcher_options(config_dir: Path = CONF) -> list[str]:
    """Every name hydra/launcher= takes here: Hydra's basic, the sweep extra's plugins, conf/'s presets."""
    return ["basic", *PLUGIN_LAUNCHERS, *public_options(config_dir / "hydra" / "launcher")]


def _group_values(override: Any) -> list[str]:
    """The options a group override selects: each value of a sweep, else its one value (none for `~group`)."""
    if override.is_delete():
        return []
    if override.is_sweep_override():
        return [str(v) for v in override.sweep_string_iterator()]
    value = override.value()
    return [] if value is None else [str(value)]


def closest_options(value: str, options: Sequence[str]) -> list[str]:
    """The options `value` most likely meant: the closest (difflib) and any about as close (within 0.1)."""
    scored = sorted(((difflib.SequenceMatcher(None, value, o).ratio(), o) for o in options), reverse=True)
    return [o for score, o in scored if score >= max(0.5, scored[0][0] - 0.1)] if scored else []


def _option_problem(typed: str, group: str, value: str, options: list[str]) -> str:
    close = closest_options(value, options)
    hint = f"; did you mean {' or '.join(close)}?" if close else ""
    return f"{typed}: {group} has no option {value}{hint} ({group}: {', '.join(options)})"


def _launcher_problem(typed: str, value: str, config_dir: Path) -> str | None:
    plugin = launcher_plugin(value, config_dir)
    if plugin is not None:
        if installed(PLUGIN_LAUNCHERS[plugin]):
            return None
        via = "" if plugin == value else f" (it runs on {plugin})"
        return f"{typed}: the {value} launcher{via} needs the sweep extra: {SWEEP_EXTRA}"
    options = launcher_options(config_dir)
    return None if value in options else _option_problem(typed, "hydra/launcher", value, options)


def unknown_options(overrides: Sequence[str], config_dir: Path = CONF) -> str | None:
    """One line for the group overrides that select an option the group lacks (`+experiment=sma`,
    `env=small_empty,small_emtpy`), with the closest public options (difflib), and for a launcher whose
    plugin is not installed, with the install command; None when every option exists."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    try:
        parsed = OverridesParser.create().parse_overrides(list(overrides))
    except HydraException:
        return None  # Hydra reports a malformed override itself
    problems = []
    for override in parsed:
        group = override.key_or_group
        try:
            values = _group_values(override)
        except (HydraException, ValueError):
            continue
        if group == "hydra/launcher":
            problems += [p for v in values if (p := _launcher_problem(override.input_line, v, config_dir))]
        elif not group.startswith("hydra") and (config_dir / group).is_dir():
            every = {p.stem for p in (config_dir / group).glob("*.yaml")}  # a private one, asked for, is Hydra's
            public = public_options(config_dir / group)
            problems += [_option_problem(override.input_line, group, v, public) for v in values if v not in every]
    return "; ".join(problems) or None


def _first_values(overrides: Sequence[str]) -> list[str] | None:
    """The overrides with each sweep at its first value and Hydra's own keys left out; None if one does not parse."""
    from hydra.core.override_parser.overrides_parser import OverridesParser
    from hydra.errors import HydraException

    out = []
    try:
        for override in OverridesParser.create().parse_overrides(list(overrides)):
            if override.key_or_group == "hydra" or override.key_or_group.startswith(("hydra.", "hydra/")):
                continue
            if override.is_sweep_override():
                first = next(iter(override.sweep_string_iterator()))
                out.append(f"{override.get_key_element()}={first}")
            else:
                out.append(override.input_line)
    except (HydraException, StopIteration, ValueError):
        return None
    return out


def _compose(config_dir: Path, config_name: str, overrides: list[str]) -> Any:
    from hydra import compose, initialize_config_dir

    with initialize_config_dir(version_base="1.3", config_dir=str(config_dir)):
        return compose(config_name, overrides=overrides)


def _dotted_keys(node: Any, prefix: str = "") -> list[str]:
    """Every key of a composed config, dotted (`trainer`, `trainer.total_steps`, ...); values not resolved."""
    from omegaconf import DictConfig

    keys = []
    if isinstance(node, DictConfig):
        for key in node:
            name = f"{prefix}{key}"
            keys.append(name)
            keys += _dotted_keys(node._get_node(key), f"{name}.")
    return keys


def closest_keys(key: str, keys: Sequence[str]) -> list[str]:
    """The valid keys `key` most likely meant: its siblings by their last part (`trainer.totl_steps` ->
    `trainer.total_steps`), or, where its section is itself a typo, any key by its whole dotted name
    (`trainr.total_steps`)."""
    parent, _, leaf = key.rpartition(".")
    siblings = [k.rpartition(".")[2] for k in keys if k.rpartition(".")[0] == parent]
    close = [f"{parent}.{c}" if parent else c for c in difflib.get_close_matches(leaf, siblings, n=3, cutoff=0.7)]
    if close or not parent or parent in keys:  # the section exists: only its own keys are candidates
        return close
    return difflib.get_close_matches(key, keys, n=3, cutoff=0.7)


def unknown_keys(overrides: Sequence[str], config_name: str, config_dir: Path = CONF) -> str | None:
    """One line for the overrides (typed without `+`) that name no key of the config, with the closest
    valid keys (difflib); None when the config composes or fails for another reason (Hydra reports that)."""
    from hydra.errors import ConfigCompositionException

    remaining = _first_values(overrides)
    if remaining is None:
        return None
    bad: list[tuple[str, str]] = []  # (key, override as typed)
    for _ in range(len(remaining) + 1):
        try:
            cfg = _compose(config_dir, config_name, remaining)
            break
        except ConfigCompositionException as err:
            match = _COULD_NOT.match(str(err))
            culprit = [o for o in remaining if match and o.split("=", 1)[0] == match.group(1)]
            if not culprit:  # not a plain override of a missing key: Hydra's own message is the right one
                return None
            bad.append((match.group(1), culprit[0]))
            remaining.remove(culprit[0])
        except Exception:  # any other failure is Hydra's to report, as it would be without this check
            return None
    else:
        return None
    if not bad:
        return None
    keys = _dotted_keys(cfg)
    parts = []
    for key, typed in bad:
        close = closest_keys(key, keys)
        if close:
            parts.append(f"{key} is not a config key; did you mean {' or '.join(close)}?")
        else:
            value = typed.split("=", 1)[1] if "=" in typed else ""
            parts.append(f"{key} is not a config key (none is close; a new key is added with +{key}={value})")
    return "; ".join(parts)


def exit_on_override_typos(prog: str, config_name: str, argv: Sequence[str] | None = None) -> None:
    """Exit with one error line (status 1, as Hydra's errors; no traceback) when an override names no
    option of its group (or a launcher that is not installed) or no key.

    Called before Hydra parses the command, so no run folder is made. Commands that read another config
    (`--config-name`, `--config-dir`, `--config-path`) or only print Hydra's pages are left to Hydra.
    """
    from hydra._internal.utils import get_args_parser

    try:
        args, _ = get_args_parser().parse_known_args(list(sys.argv[1:] if argv is None else argv))
    except SystemExit:  # Hydra's parser would report this itself
        return
    if args.config_name or args.config_path or args.config_dir or args.experimental_rerun:
        return
    if args.help or args.hydra_help or args.info or args.shell_completion or not args.overrides:
        return
    message = unknown_options(args.overrides) or unknown_keys(args.overrides, config_name)
    if message:
        print(f"{prog}: error: {message}", file=sys.stderr)
        sys.exit(1)
