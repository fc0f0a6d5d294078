"""The typed scenario: one frozen, validated dataclass per TOML section.

Each ``[section]`` of a scenario file is parsed into the dataclass of
:data:`SECTIONS` (``[reference]`` into :class:`ReferenceSection`, ...), and the
sections into one :class:`ScenarioConfig`. The sections are written in
:mod:`ringnav.scenarios.sections` and, for the robot replica,
:mod:`ringnav.scenarios.replica_sections`; this module gathers and re-exports
them. Every field, declared with :func:`~ringnav.scenarios.fields.setting`, carries its scenario
:class:`~ringnav.scenarios.keys.Key` in its metadata (TOML kind, choices,
default, unit and meaning); :mod:`ringnav.scenarios.schema` derives ``SCHEMA``
from them, so the keys a file may use are exactly the fields read here.

A section checks its own fields and names them bare (``rho: must be > 0``);
the loader adds the section (:func:`prefixed`), so the message reads
``reference.rho: must be > 0``. A range the model checks (the ring's radius,
the gains, ...) is checked by the model only, when the scenario is built.

Where the kinds of a section differ, :meth:`ReferenceSection.select` and
:meth:`DisturbanceSection.select` give the typed view of the kind in use
(:class:`VdpReference` or :class:`CircleReference`; :class:`SinusoidDisturbance`,
:class:`RandomDisturbance`, :class:`FunctionDisturbance` or ``None``).

A required key that the scenario does not give (``robot.x0`` in a phase
portrait, say) leaves its section unset; reading that section raises
``robot.x0: is required but not set``, as the flat view does.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import MISSING, dataclass, field, fields
from typing import Any, TypeVar

from ringnav.core.errors import ConfigError, prefixed
from ringnav.scenarios.fields import NOT_SET, section_keys, setting
from ringnav.scenarios.fleet_section import FleetSection
from ringnav.scenarios.keys import REQUIRED, Key
from ringnav.scenarios.replica_sections import (
    EstimatorSection,
    FaultsSection,
    PlantSection,
    RuntimeSection,
    SensorsSection,
)
from ringnav.scenarios.sections import (
    CircleReference,
    ControllerSection,
    DisturbanceSection,
    FunctionDisturbance,
    ManeuverSection,
    PaperSection,
    RandomDisturbance,
    ReferenceSection,
    RobotSection,
    ScenarioSection,
    SimSection,
    SinusoidDisturbance,
    VdpReference,
)

__all__ = [
    "NOT_SET",
    "SECTIONS",
    "CircleReference",
    "ControllerSection",
    "DisturbanceSection",
    "EstimatorSection",
    "FaultsSection",
    "FleetSection",
    "FunctionDisturbance",
    "ManeuverSection",
    "PaperSection",
    "PlantSection",
    "RandomDisturbance",
    "ReferenceSection",
    "RobotSection",
    "RuntimeSection",
    "ScenarioConfig",
    "ScenarioSection",
    "SensorsSection",
    "SimSection",
    "SinusoidDisturbance",
    "VdpReference",
    "parse_values",
    "prefixed",
    "section_keys",
    "setting",
]


#: The sections of a scenario file, in the order of ``ringnav scenarios --keys``.
SECTIONS: dict[str, type] = {
    cls.SECTION: cls
    for cls in (
        ScenarioSection,
        ReferenceSection,
        RobotSection,
        ControllerSection,
        DisturbanceSection,
        SimSection,
        ManeuverSection,
        PaperSection,
        PlantSection,
        SensorsSection,
        EstimatorSection,
        RuntimeSection,
        FaultsSection,
        FleetSection,
    )
}

_S = TypeVar("_S")

#: Per section: (field name, its ``section.key``, its Key, whether it must be given).
_FIELDS: dict[str, tuple[tuple[str, str, Key, bool], ...]] = {
    section: tuple(
        (f.name, f"{section}.{f.name}", f.metadata["key"], f.default is MISSING)
        for f in fields(cls)
    )
    for section, cls in SECTIONS.items()
}


def parse_values(raw: Mapping[str, Any]) -> dict[str, Any]:
    """Parse flat ``section.key`` values by their key kinds; fill in the defaults.

    Keys that ``raw`` does not give and that have no default are left out. Each
    value is checked under its bare name and reported as ``section.key``.
    """
    values: dict[str, Any] = {}
    for section in SECTIONS:
        with prefixed(section):
            for name, fname, key, _ in _FIELDS[section]:
                if fname in raw:
                    values[fname] = key.parse(name, raw[fname])
                elif key.default is not REQUIRED:
                    values[fname] = key.default
    return values


@dataclass(frozen=True, slots=True, kw_only=True)
class ScenarioConfig:
    """The typed scenario: one validated section dataclass per ``[section]``.

    Built from the flat parsed values by :meth:`from_values` (the loader does it
    when a scenario is loaded). A section whose required key is not set is left
    unset; reading it raises :class:`~ringnav.core.errors.ConfigError` naming that key.
    """

    sections: Mapping[str, object]
    unset: Mapping[str, str] = field(default_factory=dict)

    @classmethod
    def from_values(cls, values: Mapping[str, Any]) -> ScenarioConfig:
        """Build and validate every section that has all its required keys."""
        sections: dict[str, object] = {}
        unset: dict[str, str] = {}
        for section, section_cls in SECTIONS.items():
            kwargs: dict[str, Any] = {}
            for name, fname, _, required in _FIELDS[section]:
                if fname in values:
                    kwargs[name] = values[fname]
                elif required:
                    unset.setdefault(section, fname)
            if section in unset:
                continue
            with prefixed(section):
                sections[section] = section_cls(**kwargs)
        return cls(sections=sections, unset=unset)

    def _section(self, name: str, kind: type[_S]) -> _S:
        if name in self.unset:
            raise ConfigError(self.unset[name], NOT_SET)
        out = self.sections[name]
        assert isinstance(out, kind)
        return out

    @property
    def scenario(self) -> ScenarioSection:
        """``[scenario]``."""
        return self._section("scenario", ScenarioSection)

    @property
    def reference(self) -> ReferenceSection:
        """``[reference]``."""
        return self._section("reference", ReferenceSection)

    @property
    def robot(self) -> RobotSection:
        """``[robot]``."""
        return self._section("robot", RobotSection)

    @property
    def controller(self) -> ControllerSection:
        """``[controller]``."""
        return self._section("controller", ControllerSection)

    @property
    def disturbance(self) -> DisturbanceSection:
        """``[disturbance]``."""
        return self._section("disturbance", DisturbanceSection)

    @property
    def sim(self) -> SimSection:
        """``[sim]``."""
        return self._section("sim", SimSection)

    @property
    def maneuver(self) -> ManeuverSection:
        """``[maneuver]``."""
        return self._section("maneuver", ManeuverSection)

    @property
    def paper(self) -> PaperSection:
        """``[paper]``."""
        return self._section("paper", PaperSection)

    @property
    def plant(self) -> PlantSection:
        """``[plant]``."""
        return self._section("plant", PlantSection)

    @property
    def sensors(self) -> SensorsSection:
        """``[sensors]``."""
        return self._section("sensors", SensorsSection)

    @property
    def estimator(self) -> EstimatorSection:
        """``[estimator]``."""
        return self._section("estimator", EstimatorSection)

    @property
    def runtime(self) -> RuntimeSection:
        """``[runtime]``."""
        return self._section("runtime", RuntimeSection)

    @property
    def faults(self) -> FaultsSection:
        """``[faults]``."""
        return self._section("faults", FaultsSection)

    @property
    def fleet(self) -> FleetSection:
        """``[fleet]`` (``scenario.kind = 'fleet'``)."""
        return self._section("fleet", FleetSection)
