"""Scenario files: one ROS 2 params file with a section per node (`/**/plant:` ...).

The same file works with `ros2 run <pkg> <node> --ros-args --params-file FILE`.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path

import yaml

from .processes import NODE_MODULES


class ScenarioError(ValueError):
    """A scenario file that cannot run, with the file and the parameter at fault."""


# The most values a node's section may hold with every YAML alias expanded: yaml.safe_load
# shares an aliased object rather than copying it, but every walker of the parameters after
# it does expand it (the non-finite check, the check cache's key, rcl), so nine levels of nine
# aliases (a few hundred bytes) are 9**9 values to walk: `ship-sim run` hung there.  A ROS
# parameter is one value or a flat list; the packaged scenarios hold fewer than 1,000 values.
MAX_SECTION_VALUES = 100_000


def _expanded_sizes(value, sizes: dict[int, int], open_ids: set[int], name: str) -> int:
    """The number of values in value with every alias expanded, each shared object counted
    once per use but walked once (sizes, by id); raise ScenarioError (the message without the
    file) naming the parameter that contains itself."""
    if not isinstance(value, dict | list):
        return 1
    key = id(value)
    if key in sizes:
        return sizes[key]
    if key in open_ids:
        raise ScenarioError(f"parameter '{name}': contains itself (an alias inside its own anchor)")
    open_ids.add(key)
    if isinstance(value, dict):
        total = 1 + sum(
            _expanded_sizes(v, sizes, open_ids, f"{name}.{k}" if name else str(k)) for k, v in value.items()
        )
    else:
        total = 1 + sum(_expanded_sizes(v, sizes, open_ids, name) for v in value)
    open_ids.discard(key)
    sizes[key] = total
    return total


def check_size(parameters: dict) -> None:
    """Raise ScenarioError (the message without the file) if parameters, aliases expanded, hold
    more than MAX_SECTION_VALUES values or contain themselves: in time linear in the file,
    before anything expands them."""
    sizes: dict[int, int] = {}
    try:
        total = _expanded_sizes(parameters, sizes, set(), "")
    except RecursionError:
        raise ScenarioError("parameters nested too deeply") from None
    if total <= MAX_SECTION_VALUES:
        return
    prefix, value = "", parameters
    while True:  # down to the parameters too large themselves (an anchor and its aliases alike)
        over = [(k, v) for k, v in value.items() if sizes.get(id(v), 1) > MAX_SECTION_VALUES]
        if len(over) != 1 or not isinstance(over[0][1], dict):
            break
        prefix, value = f"{prefix}{over[0][0]}.", over[0][1]
    names = ", ".join(f"'{prefix}{k}'" for k, _ in over) or "all of them together"
    raise ScenarioError(
        f"parameter(s) {names}: each expands to more than {MAX_SECTION_VALUES} values (aliases of "
        f"aliases? {total} values in all); a ROS parameter is one value or a flat list"
    )


@dataclass(frozen=True)
class Scenario:
    path: Path
    name: str
    parameters: dict[str, dict[str, object]]  # node name -> its ros__parameters

    @property
    def nodes(self) -> list[str]:
        return list(self.parameters)


def packaged_scenarios() -> dict[str, Path]:
    folder = resources.files("ship_bringup") / "scenarios"
    return {Path(str(p)).stem: Path(str(p)) for p in folder.iterdir() if str(p).endswith(".yaml")}


def resolve_scenario(name_or_path: str) -> Path:
    """A path as given, or the packaged scenario of that name."""
    path = Path(name_or_path)
    if path.suffix in (".yaml", ".yml") or path.exists():
        return path
    shipped = packaged_scenarios()
    if name_or_path in shipped:
        return shipped[name_or_path]
    raise ScenarioError(
        f"no scenario file {name_or_path} and no packaged scenario of that name ({sorted(shipped)})"
    )


def load_scenario(name_or_path: str) -> Scenario:
    path = resolve_scenario(name_or_path)
    try:
        data = yaml.safe_load(path.read_text(encoding="utf-8"))
    except OSError as exc:
        raise ScenarioError(f"scenario {path}: cannot read it: {exc.strerror}") from exc
    except UnicodeDecodeError as exc:
        raise ScenarioError(
            f"scenario {path}: not UTF-8 text (byte 0x{exc.object[exc.start]:02x} at offset {exc.start})"
        ) from exc
    except yaml.YAMLError as exc:
        raise ScenarioError(f"scenario {path}: not valid YAML: {' '.join(str(exc).split())}") from exc
    if not isinstance(data, dict) or not data:
        raise ScenarioError(f"scenario {path}: must map node names to their ros__parameters")
    parameters: dict[str, dict[str, object]] = {}
    for key, section in data.items():
        node = str(key).rsplit("/", 1)[-1]
        if node not in NODE_MODULES:
            raise ScenarioError(
                f"scenario {path}: section '{key}': unknown node (expected {sorted(NODE_MODULES)})"
            )
        if not isinstance(section, dict) or not isinstance(section.get("ros__parameters"), dict):
            raise ScenarioError(f"scenario {path}: section '{key}': needs a 'ros__parameters' mapping")
        try:
            check_size(section["ros__parameters"])
        except ScenarioError as exc:
            raise ScenarioError(f"scenario {path}: node '{node}': {exc}") from None
        parameters[node] = section["ros__parameters"]
    if "plant" not in parameters:
        raise ScenarioError(f"scenario {path}: has no plant section; the plant drives every run")
    return Scenario(path=path, name=path.stem, parameters=parameters)
