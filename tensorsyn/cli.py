"""The launchers' entry point: ``@hydra_main("synergy")`` instead of ``@hydra.main(...)``.

It adds what a user at the command line needs on top of Hydra:

- errors in the user's inputs (a missing or unreadable data file, a bad dataset) are one line naming
  the file, not a traceback (``run.json`` still records the failure);
- an override whose key or config-group option does not exist gets "did you mean ..." with the
  nearest one (``model.latentdim=3`` -> ``model.latent_dim``).
"""

from __future__ import annotations

import difflib
import functools
import sys
from typing import Any, Callable

import hydra
from omegaconf import DictConfig, OmegaConf

from tensorsyn.data.store import DatasetError
from tensorsyn.paths import conf_dir
from tensorsyn.runs import NoResult

CONF = conf_dir()
USER_ERRORS = (DatasetError, FileNotFoundError, NoResult)


def hydra_main(config_name: str) -> Callable[[Callable[[DictConfig], Any]], Callable[[], Any]]:
    """Decorate a launcher's ``main(cfg)``: Hydra with ``conf/<config_name>.yaml``, one-line user errors,
    "did you mean" for unknown override keys."""
    def decorate(task: Callable[[DictConfig], Any]) -> Callable[[], Any]:
        @functools.wraps(task)  # Hydra names the job after the launcher file through __wrapped__
        def job(cfg: DictConfig) -> Any:
            try:
                return task(cfg)
            except Exception as e:  # a user error, also inside hydra.utils.instantiate: one line
                cause = e if isinstance(e, USER_ERRORS) else e.__cause__
                if not isinstance(cause, USER_ERRORS):
                    raise
                print(f"error: {cause}", file=sys.stderr)
                raise SystemExit(1) from None

        entry = hydra.main(config_path=str(CONF), config_name=config_name, version_base="1.3")(job)

        @functools.wraps(task)
        def main() -> Any:
            try:
                return entry()
            except SystemExit as e:
                if e.code not in (0, None):
                    hint = suggest_overrides(config_name, sys.argv[1:])
                    if hint:
                        print(hint, file=sys.stderr)
                raise
        return main
    return decorate


def _groups() -> dict[str, list[str]]:
    """Config group -> its options, from the ``conf/`` folders."""
    return {str(d.relative_to(CONF)): sorted(p.stem for p in d.glob("*.yaml"))
            for d in CONF.rglob("*") if d.is_dir() and any(d.glob("*.yaml"))}


def _keys(node: Any, prefix: str = "") -> list[str]:
    if not OmegaConf.is_dict(node):
        return []
    out = []
    for key in node.keys():
        full = f"{prefix}{key}"
        out.append(full)
        out += _keys(node._get_node(key), f"{full}.")
    return out


def _nearest(word: str, candidates: list[str]) -> str | None:
    match = difflib.get_close_matches(word, candidates, n=1, cutoff=0.6)
    return match[0] if match else None


def suggest_overrides(config_name: str, args: list[str]) -> str | None:
    """"did you mean ..." lines for overrides in ``args`` whose key or group option does not exist in
    ``conf/<config_name>.yaml`` composed with the other group choices; None when all exist."""
    from hydra import compose, initialize_config_dir
    from hydra.core.global_hydra import GlobalHydra
    from hydra.core.override_parser.overrides_parser import OverridesParser

    try:
        overrides = OverridesParser.create().parse_overrides([a for a in args if "=" in a and not a.startswith("-")])
    except Exception:  # Hydra has already said what is wrong with the syntax
        return None
    overrides = [o for o in overrides if not o.key_or_group.startswith("hydra")]
    groups = _groups()
    hints, chosen = [], []
    for o in overrides:
        group = o.key_or_group.split("@")[0]
        if group not in groups or o.is_delete():
            continue
        value = next(iter(o.sweep_string_iterator())) if o.is_sweep_override() else o.get_value_element_as_str()
        if value in groups[group]:
            chosen.append(f"{o.key_or_group}={value}")
        else:
            near = _nearest(value, groups[group])
            hints.append(f"no option {value!r} in config group {group!r}" + (f"; did you mean {group}={near}?" if near
                         else f"; options: {', '.join(groups[group])}"))
    GlobalHydra.instance().clear()
    try:
        with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
            cfg = compose(config_name, overrides=chosen)
    except Exception:
        return "\n".join(hints) or None
    finally:
        GlobalHydra.instance().clear()
    keys = _keys(cfg)
    for o in overrides:
        key = o.key_or_group
        if key.split("@")[0] in groups or o.is_add() or o.is_force_add():
            continue
        if not _has(cfg, key):
            near = _nearest(key, keys + list(groups))
            hints.append(f"unknown config key {key!r}" + (f"; did you mean {near!r}?" if near else "")
                         + f" (to add a new key: +{key}=...)")
    return "\n".join(hints) or None


def _has(cfg: Any, key: str) -> bool:
    """Whether the dotted ``key`` names a node of ``cfg`` (a required ``???`` value counts)."""
    node = cfg
    for part in key.split("."):
        if not OmegaConf.is_dict(node) or part not in node.keys():
            return False
        node = node._get_node(part)
    return True
