"""The fleet YAML: how many gearboxes, their shared defaults and per-gearbox overrides (no ROS).

A fleet file (``config/fleet.yaml``; docs/fleet.md) holds one mapping ``fleet:`` with

- ``gearboxes``: a count n (the gearboxes are then named ``gearbox_01`` ... ``gearbox_n``, two
  digits or as many as n needs) or a list of names (each a ROS name token: a letter, then
  letters, digits and underscores; no repeats);
- ``defaults`` (optional): values of any parameter of :data:`gear_vibration_sim.params.SCHEMA`
  for every gearbox;
- ``overrides`` (optional): per gearbox name, values of any parameter for that gearbox alone
  (over the defaults).

``assignments`` (``name=value``, as the CLI's ``--set``) apply to every gearbox over the file
(``noise_seed``: the fleet's, below).

Each gearbox is a measurement of its own: unless its override sets ``noise_seed``, gearbox k
of the list (from 0) takes the fleet's ``noise_seed`` (an assignment's, else the defaults',
else the schema's 0) plus k, so two gearboxes of one configuration do not give the same
samples (they did, noise and all, an outside review). Every gearbox's seed is thus the file's
value, which a global ``-p noise_seed`` does not override (a per-node override beats it):
set the fleet's with ``--set``.

Every value is validated by :func:`gear_vibration_sim.params.updated`, gearbox by gearbox, and
a fleet file's every gearbox as its stepper will check it (:func:`load`); a bad one
raises :class:`~gear_vibration_sim.errors.ParameterError` named ``<gearbox>.<parameter>``
(``defaults.<parameter>`` when a default is bad for every gearbox), so the message names the
gearbox, the field, the value and the allowed range, before any gearbox starts. The fleet steps
every gearbox on one timer, so :data:`FLEET_WIDE` parameters must be the same for all.
"""

from __future__ import annotations

import re
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from gear_vibration_sim import params
from gear_vibration_sim.errors import ParameterError

KEYS = ("gearboxes", "defaults", "overrides")
"""The keys of the ``fleet:`` mapping."""

MAX_GEARBOXES = 10000
"""Largest fleet a file may ask for (a bound on typos, far above what one process keeps)."""

FLEET_WIDE = ("publish_rate_hz", "time_scale")
"""Parameters every gearbox of a fleet must share: one timer ticks them all."""

NOISE_SEEDS = int(params.SCHEMA["noise_seed"].high or 0)
"""The largest noise seed: gearbox k's default, the fleet's + k, wraps round past it."""

_NAME = re.compile(r"^[A-Za-z][A-Za-z0-9_]*$")


@dataclass(frozen=True)
class Fleet:
    """A validated fleet: ``names`` in order; ``values[name]``: the parameters the file sets
    for that gearbox (defaults and its overrides, validated); ``configs[name]``: its full
    configuration (every parameter).
    """

    names: tuple[str, ...]
    values: Mapping[str, Mapping[str, Any]]
    configs: Mapping[str, Mapping[str, Any]]


def gearbox_names(spec: Any) -> tuple[str, ...]:
    """The gearbox names of ``gearboxes`` (a count or a list of names); ParameterError else."""
    if isinstance(spec, int) and not isinstance(spec, bool):
        if not 1 <= spec <= MAX_GEARBOXES:
            raise ParameterError("fleet.gearboxes", spec, f"a count, 1 ≤ gearboxes ≤ "
                                 f"{MAX_GEARBOXES}, or a list of names")
        width = max(2, len(str(spec)))
        return tuple(f"gearbox_{i:0{width}d}" for i in range(1, spec + 1))
    allowed = ("a count or a non-empty list of distinct names, each a letter then letters, "
               "digits or underscores")
    if not isinstance(spec, list) or not spec or len(spec) > MAX_GEARBOXES:
        raise ParameterError("fleet.gearboxes", spec, allowed)
    for name in spec:
        if not isinstance(name, str) or not _NAME.match(name):
            raise ParameterError("fleet.gearboxes", name, allowed)
    if len(set(spec)) != len(spec):
        repeated = next(n for n in spec if spec.count(n) > 1)
        raise ParameterError("fleet.gearboxes", repeated, allowed + " (this one is repeated)")
    return tuple(spec)


def _mapping(field: str, value: Any) -> dict[str, Any]:
    if value is None:
        return {}
    if not isinstance(value, dict):
        raise ParameterError(field, value, "a mapping of parameter names to values")
    return dict(value)


def named(where: str, exc: ParameterError) -> ParameterError:
    """``exc`` renamed ``<where>.<parameter>``: where in the fleet the value was set (a
    gearbox, ``defaults``).
    """
    return ParameterError(f"{where}.{exc.name}", exc.value, exc.allowed)


def _checked(field: str, base: Mapping[str, Any], changes: Mapping[str, Any]) -> dict[str, Any]:
    """``params.updated(base, changes)`` with the error renamed ``<field>.<parameter>``."""
    try:
        params.check_names(changes)
        return params.updated(base, {k: v for k, v in changes.items()
                                     if not params.is_ros_own(k)})
    except ParameterError as exc:
        raise named(field, exc) from None


def parse(doc: Any, assignments: Iterable[str] = (), check: bool = False) -> Fleet:
    """The :class:`Fleet` of a parsed fleet file (``{"fleet": {...}}``) and ``assignments``
    for every gearbox; module docstring. ``check``: every gearbox's run checked too
    (:func:`_check_runs`).
    """
    if not isinstance(doc, dict) or not isinstance(doc.get("fleet"), dict):
        raise ParameterError("fleet", doc, "a mapping 'fleet:' with keys " + ", ".join(KEYS))
    spec = doc["fleet"]
    unknown = [k for k in spec if k not in KEYS]
    if unknown:
        raise ParameterError(f"fleet.{unknown[0]}", spec[unknown[0]], "one of the keys " +
                             ", ".join(KEYS))
    if "gearboxes" not in spec:
        raise ParameterError("fleet.gearboxes", None, "a count or a list of names (required)")
    names = gearbox_names(spec["gearboxes"])
    defaults = _mapping("defaults", spec.get("defaults"))
    overrides = _mapping("overrides", spec.get("overrides"))
    for name, value in overrides.items():
        if name not in names:
            raise ParameterError(f"overrides.{name}", value, "a gearbox of the fleet (" +
                                 ", ".join(names[:5]) + (", ..." if len(names) > 5 else "") + ")")
    forced = dict(params.parse_assignment(a) for a in assignments)
    params.updated(params.defaults(), forced)    # a bad --set named as given, not by gearbox
    seed = {"noise_seed": forced.pop("noise_seed")} if "noise_seed" in forced else {}
    base = _checked("defaults", params.defaults(), {**defaults, **seed})
    values: dict[str, dict[str, Any]] = {}
    configs: dict[str, dict[str, Any]] = {}
    for k, name in enumerate(names):
        own = {**_mapping(f"overrides.{name}", overrides.get(name)), **forced}
        if "noise_seed" not in own:            # a measurement of its own
            own["noise_seed"] = (base["noise_seed"] + k) % (NOISE_SEEDS + 1)
        configs[name] = _checked(name, base, own)
        values[name] = {k: configs[name][k] for k in {**defaults, **own}
                        if not params.is_ros_own(k)}
    first = names[0]
    for field in FLEET_WIDE:
        for name in names:
            if configs[name][field] != configs[first][field]:
                raise ParameterError(f"{name}.{field}", configs[name][field],
                                     f"{configs[first][field]!r} as for {first}: one timer "
                                     "ticks the whole fleet (set it in defaults)")
    if configs[first]["time_scale"] == 0.0:
        raise ParameterError(f"{first}.time_scale", 0.0, "time_scale > 0 (a fleet keeps a "
                             "clock; time_scale 0 is for the single node)")
    fleet = Fleet(names, values, configs)
    if check:
        _check_runs(fleet, defaults, overrides, forced)
    return fleet


def load(path: str | Path, assignments: Iterable[str] = (), check: bool = True) -> Fleet:
    """Read and validate a fleet file (:func:`parse`, every gearbox's run checked unless
    ``check`` is False: for its names alone); a file that cannot be read or parsed raises
    ParameterError naming ``--fleet`` and the file.
    """
    return parse(params.read_params_file(path, "--fleet", "a readable fleet YAML mapping",
                                         "fleet: {gearboxes: N}"), assignments, check)


def _check_runs(fleet: Fleet, defaults: Mapping[str, Any], overrides: Mapping[str, Any],
                forced: Mapping[str, Any]) -> None:
    """Raise :class:`ParameterError` for what a gearbox's stepper would refuse when it starts
    (``integrate.check_run``: a fault that does not fit its gears, the RK4 step, the
    profiles, the sensor), every gearbox checked before the first starts: a breakage beyond
    its gears' bound was refused, unnamed, after the first gearbox had started (an outside
    review). The error is named where the value was set: ``<gearbox>.<parameter>`` (its
    override, or a value no one set that the others make wrong), ``defaults.<parameter>``,
    or the ``--set`` assignment's name, with the gearbox in the allowed text. The systems it
    builds are shared by the gearboxes whose tables are alike.
    """
    from gear_vibration_sim import integrate  # the compiled core: not for parsing alone

    systems: dict[str, Any] = {}
    for name in fleet.names:
        try:
            integrate.check_run(fleet.configs[name], systems)
        except ParameterError as exc:
            own = overrides.get(name) or {}
            if exc.name in forced:
                where = exc.name
            elif exc.name not in own and exc.name in defaults:
                where = f"defaults.{exc.name}"
            else:
                raise named(name, exc) from None
            raise ParameterError(where, exc.value, f"for {name}: {exc.allowed}") from None


def command_arguments(path: str | Path, record: str = "") -> list[str]:
    """The ``gear_vibration_fleet`` arguments that run the fleet file ``path`` (``--fleet``),
    with ``record`` (``""``: the file's values; ``"true"``/``"false"``: ``--set record=...`` for
    every gearbox), after checking the file with :func:`load` (ParameterError naming the gearbox
    and the field): what the fleet launch file starts (``launch/gear_vibration_fleet.launch.py``).
    """
    assignments = [f"record={record}"] if record else []
    load(path, assignments)
    arguments = ["--fleet", str(path)]
    for assignment in assignments:
        arguments += ["--set", assignment]
    return arguments


__all__ = ["FLEET_WIDE", "KEYS", "Fleet", "command_arguments", "gearbox_names", "load", "parse"]
