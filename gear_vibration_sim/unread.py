"""Which schema parameters a configuration leaves unread, and why: one rule per case.

A sweep, a ``--set``, a dataset factor or a ``record --sweep`` of a parameter the run does not
read would change nothing, so its callers refuse it (:func:`require_read`) with the rule's
reason. Each rule of :data:`RULES` names, for a configuration, the parameters it leaves unread
and says why in one place: :func:`ignored_parameters` is the union of the rules' names,
:func:`unread_reason` the reason of the first rule that names the parameter.

Two scopes: the dynamics (``model.build_system``: what the analyses integrate) and, with
``sampled``, a recorded run's data, which also read :data:`SAMPLING`, the operating profiles
their kinds use, the sensor chain and, with ``parameter_set`` 'dimensionless', the lengths
and bases of the SI channels.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from gear_vibration_sim.errors import ParameterError
from gear_vibration_sim.params import SCHEMA

Config = Mapping[str, Any]

SAMPLING = ("sample_rate_hz", "internal_steps_per_sample", "channels", "monitor_revolutions",
            "monitor_settle_time_constants")
"""The ``stream`` parameters a recorded run's data depend on: the samples and the condition
indicators it records (not ``publish_rate_hz``, which splits the same samples into messages,
``time_scale``, pacing only, nor ``frame_id``, a header's text)."""
BEARING_DIMENSIONLESS = ("mass_ratio", "bearing_stiffness", "bearing_damping",
                         "bearing_clearance", "bearing_load")
"""The dimensionless parameters of the bearings' equations (with the group ``bearing``: what
the torsional model, which has no bearings, does not read)."""
PROFILE_KIND_FIELDS = {"constant": (), "ramp": ("end", "duration_s"), "steps": ("steps",),
                  "sine": ("amplitude", "period_s"), "file": ("file",)}
"""What each kind of profile reads of its ``<quantity>_profile_*`` parameters
(``profiles._profile``; ``end`` and ``amplitude`` carry the unit, ``_rpm`` or ``_nm``)."""
PROFILES = ("speed_profile", "load_profile")


def _group(*groups: str) -> set[str]:
    """The schema parameters of ``groups``."""
    return {n for n, p in SCHEMA.items() if p.group in groups}


def _profile_kinds(prefix: str, name: str) -> list[str]:
    """The kinds of profile that read ``name``, one of the ``<prefix>_*`` parameters
    (:data:`PROFILE_KIND_FIELDS`).
    """
    field = name.removeprefix(f"{prefix}_")
    return [k for k, fields in PROFILE_KIND_FIELDS.items()
            if any(field.startswith(f) for f in fields)]


def _profile_prefix(name: str) -> str:
    """``speed_profile`` or ``load_profile``, whose parameter ``name`` is."""
    return next(prefix for prefix in PROFILES if name.startswith(f"{prefix}_"))


@dataclass(frozen=True)
class Rule:
    """Parameters a configuration leaves unread (``names(cfg, sampled)``) and why
    (``why(cfg, name)``, the end of the sentence "this one would change nothing: ...").
    """

    names: Callable[[Config, bool], set[str]]
    why: Callable[[Config, str], str]


def _when(condition: bool, names: set[str]) -> set[str]:
    return names if condition else set()


def _dimensionless_operating(cfg: Config, sampled: bool) -> set[str]:
    """With ``parameter_set`` 'dimensionless': the operating point and the bearings, but speed
    and load where they set the ISO friction coefficient, and, sampled, the profiles' bases
    and b_c, the length of every SI channel.
    """
    if cfg["parameter_set"] != "dimensionless":
        return set()
    names = _group("operating", "bearing")
    if cfg["friction_model"] == "iso":
        names -= {"speed_rpm", "load_torque_nm"}
    if sampled:
        names -= {"speed_rpm", "load_torque_nm", "half_backlash_m", "transmission_error_m"}
    return names


def _unread_profile_fields(cfg: Config, sampled: bool) -> set[str]:
    """Sampled: the ``<quantity>_profile_*`` parameters the running profiles' kinds do not
    read.
    """
    if not sampled:
        return set()
    return {name for prefix in PROFILES for name in SCHEMA
            if name.startswith(f"{prefix}_") and cfg[prefix] not in _profile_kinds(prefix, name)}


def _profile_why(cfg: Config, name: str) -> str:
    prefix = _profile_prefix(name)
    return (f"a {prefix} '{cfg[prefix]}' reads no {name} (a "
            f"'{', '.join(_profile_kinds(prefix, name))}' one does)")


RULES: tuple[Rule, ...] = (
    Rule(lambda cfg, sampled: {"fractal_seed"},
         lambda cfg, name: (
             "it seeds only the 3-D surface of the 'surface' command and the figures; the mesh "
             "reads the 2-D profile of eq. 2, which has no random phases (a replicate of a "
             "gear is another accuracy_seed with accuracy_grade > 0, of a measurement "
             "another noise_seed)")),
    Rule(lambda cfg, sampled: _when(cfg["fractal_dimension"] == 0,
                                    _group("surface") - {"fractal_dimension"}),
         lambda cfg, name: (
             "the fractal_* surface is read only with a fractal_dimension other than 0 (here "
             "fractal_dimension=0: smooth teeth)")),
    Rule(lambda cfg, sampled: _when(cfg["friction_model"] == "iso", {"friction_coefficient"}),
         lambda cfg, name: (
             "it is read only with friction_model=constant (here friction_model="
             f"{cfg['friction_model']})")),
    Rule(lambda cfg, sampled: _when(cfg["friction_model"] != "iso",
                                    {"surface_roughness_um", "oil_viscosity_mpas"}),
         lambda cfg, name: (
             "it is read only with friction_model=iso (here friction_model="
             f"{cfg['friction_model']})")),
    Rule(lambda cfg, sampled: _when(cfg["stiffness_model"] != "sinusoidal",
                                    {"stiffness_variation"}),
         lambda cfg, name: (
             "it is read only with stiffness_model=sinusoidal (here stiffness_model="
             f"{cfg['stiffness_model']})")),
    Rule(lambda cfg, sampled: _when(cfg["stiffness_model"] == "sinusoidal", _group("faults")),
         lambda cfg, name: (
             "a tooth fault needs stiffness_model=potential-energy (here stiffness_model="
             f"{cfg['stiffness_model']})")),
    # its housing modes, which no bearing force drives, still set the settling time the
    # condition indicators wait for: read
    Rule(lambda cfg, sampled: _when(cfg["model"] == "torsional",
                                    _group("bearing") | set(BEARING_DIMENSIONLESS)),
         lambda cfg, name: "the torsional model has no bearings (here model=torsional)"),
    Rule(lambda cfg, sampled: {"teeth_ring" if cfg["pair"] == "external" else "teeth_sun"},
         lambda cfg, name: (
             f"the {cfg['pair']} pair has no {name.removeprefix('teeth_')} (here pair="
             f"{cfg['pair']}: 'external' is sun-planet, 'internal' planet-ring)")),
    Rule(lambda cfg, sampled: _when(not cfg["fillet_foundation"], {"root_bore_ratio"}),
         lambda cfg, name: (
             "it is read only with fillet_foundation=true (here fillet_foundation=false)")),
    Rule(lambda cfg, sampled: _when(sampled and cfg["accelerometer_noise_density"] == 0
                                    and cfg["tacho_jitter_s"] == 0, {"noise_seed"}),
         lambda cfg, name: (
             "it seeds the sensor noise and the tachometer jitter, both off here "
             "(accelerometer_noise_density=0, tacho_jitter_s=0)")),
    Rule(lambda cfg, sampled: _when(sampled and cfg["adc_bits"] == 0, {"adc_full_scale_m_s2"}),
         lambda cfg, name: (
             "an ideal ADC has no span (here adc_bits=0: no quantisation, no clipping)")),
    # the sinusoidal stiffness reads stiffness_variation with either set
    Rule(lambda cfg, sampled: _when(cfg["parameter_set"] == "physical",
                                    _group("dimensionless") - {"stiffness_variation"}),
         lambda cfg, name: (
             "the dimensionless set is read only with parameter_set=dimensionless, as in the "
             f"config/paper presets (here parameter_set={cfg['parameter_set']})")),
    Rule(_dimensionless_operating,
         lambda cfg, name: (
             "with parameter_set=dimensionless the dimensionless set gives the operating "
             "point and bearings")),
    Rule(lambda cfg, sampled: _when(not sampled, _group("sensor", "profile")),
         lambda cfg, name: (
             f"a {SCHEMA[name].group} parameter: the model's equations run at the nominal "
             "speed_rpm and load_torque_nm, and the sensor chain and the operating profiles "
             "act only in the streamed and recorded runs (the node, record, dataset)")),
    Rule(_unread_profile_fields, _profile_why),
    Rule(lambda cfg, sampled: _when(not sampled, _group("recording", "stream")),
         lambda cfg, name: (
             f"a {SCHEMA[name].group} parameter, which the dynamics do not depend on")),
    Rule(lambda cfg, sampled: _when(sampled, _group("recording", "stream") - set(SAMPLING)),
         lambda cfg, name: f"a {SCHEMA[name].group} parameter, which the data do not depend on"),
)
"""The rules, the more specific first: a parameter's reason is its first rule's."""


def ignored_parameters(cfg: Config, sampled: bool = False) -> frozenset[str]:
    """Schema parameters that ``model.build_system`` does not read for ``cfg``'s choices
    (``sampled``: nor the data of a recorded run; module docstring): the union of
    :data:`RULES`. Changing one changes nothing the dynamics (the data) see.
    """
    return frozenset().union(*(rule.names(cfg, sampled) for rule in RULES))


def unread_reason(cfg: Config, name: str, sampled: bool = False) -> str | None:
    """Why ``name`` changes nothing for ``cfg`` (the allowed range of a refusal): its first
    rule's reason; None when it is read.
    """
    for rule in RULES:
        if name in rule.names(cfg, sampled):
            return (f"a parameter the {'run' if sampled else 'model'} reads (this one would "
                    f"change nothing: {rule.why(cfg, name)})")
    return None


def require_read(cfg: Config, name: str, value: Any, sampled: bool = False) -> None:
    """Raise :class:`ParameterError` if ``name`` is one of :func:`ignored_parameters` for
    ``cfg`` (a sweep or a --set of it would change nothing; ``sampled``: a recorded run's
    samples).
    """
    reason = unread_reason(cfg, name, sampled)
    if reason is not None:
        raise ParameterError(name, value, reason)
