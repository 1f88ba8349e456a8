"""Every YAML in every config group builds what it names, and ships no value that contradicts its
constructor's default: composing a component in code gives the same system as the config does.

For each node with a ``_target_`` (the group files and the nodes inside them and the primary
configs): the target imports, every key is a parameter it accepts, and a parameter with a default in
tensorsyn/tasks code has a value the YAMLs ship for it. Where several YAMLs configure one target
differently (the three BC-GPLVM back constraints, the five force experiments) the code default must
be one of their values. Dataclass fields built from nested mappings are compared field by field. A
default of None or an empty container means "absent" (an optional input), not a value. Values that
interpolate (``${...}``) or are required (``???``) are left to the composed config. Third-party
targets (TorchRL, dm-control) are only checked for their parameter names. Nodes whose target needs
nothing else are instantiated.
"""

from __future__ import annotations

import dataclasses
import inspect
import math
import re
from pathlib import Path

import hydra
import pytest
from omegaconf import DictConfig, ListConfig, OmegaConf

CONF = Path(__file__).resolve().parents[1] / "conf"
YAMLS = sorted(p for p in CONF.rglob("*.yaml") if "hydra" not in p.relative_to(CONF).parts)
_HYDRA_KEYS = {"_target_", "_partial_", "_recursive_", "_convert_", "_args_", "defaults"}
OURS = ("tensorsyn.", "tasks.")


def _raw(node):
    """The node as plain Python, interpolations and ??? kept as strings (never resolved)."""
    if isinstance(node, DictConfig):
        return {str(k): _raw(node._get_node(k)) for k in node.keys()}
    if isinstance(node, ListConfig):
        return [_raw(node._get_node(i)) for i in range(len(node))]
    value = node._value() if hasattr(node, "_value") else node
    return value


def _unresolved(value) -> bool:
    if isinstance(value, str):
        return value.startswith("${") or value == "???"
    if isinstance(value, dict):
        return any(_unresolved(v) for v in value.values())
    if isinstance(value, list):
        return any(_unresolved(v) for v in value)
    return False


def _plain(value):
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    return value


def _same(a, b) -> bool:
    a, b = _plain(a), _plain(b)
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b or a == b and type(a) is type(b)
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return math.isclose(a, b, rel_tol=1e-12, abs_tol=0.0)
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict) and isinstance(b, dict):
        return a.keys() == b.keys() and all(_same(a[k], b[k]) for k in a)
    return a == b


def _defaults(target) -> dict[str, object]:
    """Parameter -> default in code (dataclass factories called); parameters without one are absent."""
    out = {}
    if dataclasses.is_dataclass(target):
        for f in dataclasses.fields(target):
            if f.default is not dataclasses.MISSING:
                out[f.name] = f.default
            elif f.default_factory is not dataclasses.MISSING:
                out[f.name] = f.default_factory()
        return out
    fn = target.__init__ if inspect.isclass(target) else target
    for name, p in inspect.signature(fn).parameters.items():
        if p.default is not inspect.Parameter.empty:
            out[name] = p.default
    return out


def _accepts(target) -> tuple[set[str], bool]:
    if dataclasses.is_dataclass(target):
        return {f.name for f in dataclasses.fields(target) if f.init}, False
    fn = target.__init__ if inspect.isclass(target) else target
    params = inspect.signature(fn).parameters
    return set(params), any(p.kind is inspect.Parameter.VAR_KEYWORD for p in params.values())


def _absent(default) -> bool:
    return default is None or (isinstance(default, (list, tuple, dict, set)) and not default)


def _compare(where: str, yaml_value, default, problems: list[str], shipped=()) -> None:
    """``shipped``: every value the YAMLs give this (target, parameter); the default may be any of them."""
    if _unresolved(yaml_value) or _absent(default):
        return
    if dataclasses.is_dataclass(default) and isinstance(yaml_value, dict):
        fields = {f.name: getattr(default, f.name) for f in dataclasses.fields(default)}
        for key, value in yaml_value.items():
            if key not in fields:
                problems.append(f"{where}.{key}: not a field of {type(default).__name__}")
            else:
                _compare(f"{where}.{key}", value, fields[key], problems)
        return
    if isinstance(yaml_value, dict) and "_target_" in yaml_value:
        return  # its own node, checked on its own
    if not any(_same(v, default) for v in (yaml_value, *shipped)):
        problems.append(f"{where}: config {yaml_value!r} but the code default is {_plain(default)!r}")


def _nodes(value, path: str = ""):
    """Every mapping with a ``_target_`` in a raw config, with its dotted path."""
    if isinstance(value, dict):
        if "_target_" in value:
            yield path, value
        for key, child in value.items():
            yield from _nodes(child, f"{path}.{key}" if path else key)
    elif isinstance(value, list):
        for i, child in enumerate(value):
            yield from _nodes(child, f"{path}[{i}]")


def _all_nodes():
    for path in YAMLS:
        for where, node in _nodes(_raw(OmegaConf.load(path))):
            yield path, where, node


def _shipped() -> dict[tuple[str, str], list]:
    """(target, parameter) -> the values the YAMLs give it; a YAML of that target that leaves the
    parameter out ships the code default, so the default is accepted then."""
    nodes: dict[str, list[dict]] = {}
    for _, _, node in _all_nodes():
        nodes.setdefault(node["_target_"], []).append(node)
    out: dict[tuple[str, str], list] = {}
    for target, group in nodes.items():
        try:
            defaults = _defaults(hydra.utils.get_object(target))
        except Exception:  # noqa: BLE001 - reported by check_node
            continue
        for key in {k for n in group for k in n}:
            out[(target, key)] = [n[key] for n in group if key in n]
            if len(out[(target, key)]) < len(group) and key in defaults:
                out[(target, key)].append(defaults[key])
    return out


SHIPPED = _shipped()


def check_node(where: str, node: dict, shipped: dict | None = None) -> list[str]:
    problems: list[str] = []
    try:
        target = hydra.utils.get_object(node["_target_"])
    except Exception as e:  # noqa: BLE001 - the message is the finding
        return [f"{where}: _target_ {node['_target_']!r} does not import ({type(e).__name__}: {e})"]
    accepted, var_kw = _accepts(target)
    defaults = _defaults(target)
    for key, value in node.items():
        if key in _HYDRA_KEYS:
            continue
        if key not in accepted and not var_kw:
            problems.append(f"{where}.{key}: {node['_target_']} takes no parameter {key!r}")
        elif key in defaults and node["_target_"].startswith(OURS):
            _compare(f"{where}.{key}", value, defaults[key], problems,
                     (SHIPPED if shipped is None else shipped).get((node["_target_"], key), ()))
    return problems


def _instantiable(node: dict, target) -> bool:
    if _unresolved(node) or node.get("_partial_"):
        return False
    required = [n for n in _accepts(target)[0] - {"self"} if n not in _defaults(target)]
    if dataclasses.is_dataclass(target) or inspect.isclass(target):
        fn = None if dataclasses.is_dataclass(target) else target.__init__
        if fn is not None:
            params = inspect.signature(fn).parameters
            required = [n for n, p in params.items() if n != "self" and p.default is inspect.Parameter.empty
                        and p.kind not in (p.VAR_POSITIONAL, p.VAR_KEYWORD)]
    return all(r in node for r in required) and not any(
        isinstance(v, dict) and "_target_" in v for v in node.values())


# Contradictions known and left to their owner; the test fails once one is fixed, so the entry goes.
KNOWN: dict[str, str] = {}


@pytest.mark.parametrize("path", YAMLS, ids=lambda p: str(p.relative_to(CONF)))
def test_config_matches_its_constructor(path):
    raw = _raw(OmegaConf.load(path))
    problems, known = [], []
    for where, node in _nodes(raw):
        label = f"{path.relative_to(CONF)}:{where or '<root>'}"
        found = check_node(label, node)
        known += [p for p in found if p.split(":", 2)[0] + ":" + p.split(":", 2)[1] in KNOWN]
        problems += [p for p in found if p not in known]
        if not found:
            target = hydra.utils.get_object(node["_target_"])
            if _instantiable(node, target):
                hydra.utils.instantiate(OmegaConf.create(node))
    assert not problems, "\n".join(problems)
    expected = [k for k in KNOWN if k.startswith(f"{path.relative_to(CONF)}:")]
    assert len(known) == len(expected), f"fixed, remove from KNOWN: {set(expected) - {p.split(': config')[0] for p in known}}"


def test_the_check_finds_a_contradiction():
    """The test above would fail if a shipped value and a code default disagreed."""
    node = {"_target_": "tensorsyn.control.GraspSizeController", "n_tips": 5, "tips": [0, 1], "g_min": 0.0,
            "g_max": 0.1, "K": 0.004, "gian": 2.0}
    problems = check_node("x", node, shipped={})
    assert any("x.K: config 0.004 but the code default is 0.0008" in p for p in problems)
    assert any("takes no parameter 'gian'" in p for p in problems)


# Groups whose options write outside their own node, each option alike (README "config tree"): env/ gives
# tog.yaml's `task` node its factory; the others set keys of the primary itself.
PACKAGES = {"env": "task", "scale": "_global_", "tog_sizes": "_global_", "sizes": "_global_", "evaluation": "_global_"}


def _package(path: Path) -> str | None:
    for line in path.read_text().splitlines():
        if not line.startswith("#"):
            return None
        if m := re.match(r"#\s*@package\s+(\S+)", line):
            return m.group(1)
    return None


def test_group_options_write_their_own_node():
    """A group option fills its group's node, never another group's, unless its group is listed above."""
    options = [p for p in YAMLS if len(p.relative_to(CONF).parts) > 1]
    wrong = {str(p.relative_to(CONF)): _package(p) for p in options
             if _package(p) != PACKAGES.get(str(p.parent.relative_to(CONF)))}
    assert not wrong, f"# @package not as PACKAGES says: {wrong}"
    assert {str(p.parent.relative_to(CONF)) for p in options if _package(p)} == set(PACKAGES)


def test_scale_is_a_size_name_each_launcher_reads_its_own_way():
    """scale=paper: chapter 5 takes its row of conf/sizes/chapter5.yaml and gets none of TOG's keys; TOG
    merges conf/tog_sizes/paper.yaml; TOG refuses chapter 5's scale=medium instead of running its defaults."""
    from hydra import compose, initialize_config_dir
    from hydra.errors import MissingConfigException

    with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
        sampler, tog = (compose(name, overrides=["scale=paper"]) for name in ("sampler", "tog"))
        assert sampler.generation.per_cell == 5000 and not {"train", "ppo", "policy", "task"} & set(sampler)
        assert tog.train.n_envs == 2048 and tog.policy.mlp == [768, 512, 256]
        assert compose("tog").train.n_envs == 32
        with pytest.raises(MissingConfigException, match="tog_sizes/medium"):
            compose("tog", overrides=["scale=medium"])
