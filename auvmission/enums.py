"""The option values of auvmission: one :class:`enum.StrEnum` a key or option that takes a name.

The mission file (:mod:`auvmission.config`), the library and the command line's ``click.Choice``
all read the valid names from here, so a name is added or renamed in one place. Members are
strings (``StrEnum``): they compare equal to the plain strings a TOML file or a keyword holds,
and :meth:`OptionEnum.check` names the valid values when a string is not one of them.

>>> ObservationMode.CORRELATED == "correlated"
True
>>> SonarLegs.values()
('parallel', 'all', 'logged')
>>> SonarLegs.check("sonar_legs", "some")
Traceback (most recent call last):
...
auvmission.errors.InputError: sonar_legs = 'some' is not valid: use one of parallel, all, logged
"""

from __future__ import annotations

from enum import StrEnum

from auvmission.errors import InputError

__all__ = [
    "AltitudeFrame",
    "LrcModel",
    "MissionType",
    "NavigationModelKind",
    "Objective",
    "ObservationMode",
    "OptionEnum",
    "Profile",
    "Severity",
    "SonarControl",
    "SonarLegs",
    "StartCorner",
]


class OptionEnum(StrEnum):
    """Base of the option enums: the valid names in order, and a check that lists them."""

    @classmethod
    def values(cls) -> tuple[str, ...]:
        """The valid names, in the documented order (the first is the default where one is)."""
        return tuple(member.value for member in cls)

    @classmethod
    def check(cls, name: str, value: object) -> None:
        """Raise :class:`~auvmission.errors.InputError` naming ``name`` and the valid values
        unless ``value`` is one of them.

        >>> Profile.check("profile", "ardusub")
        """
        if value not in cls.values():
            raise InputError(f"{name} = {value!r} is not valid: use one of {', '.join(cls.values())}")


class Profile(OptionEnum):
    """``[vehicle] profile`` and ``check --vehicle``: whose mission rules the items follow."""

    ARDUSUB = "ardusub"
    GENERIC = "generic"


class LrcModel(OptionEnum):
    """``[sensor] lrc``: the shape of the sonar's lateral range curve l(r)."""

    INVERSE_CUBE = "inverse-cube"
    DEFINITE_RANGE = "definite-range"
    TABLE = "table"


class ObservationMode(OptionEnum):
    """``[requirements] observations`` and ``evaluate --observations``: how the looks at a cell
    combine into P(Z >= D_min)."""

    CORRELATED = "correlated"
    INDEPENDENT = "independent"
    MONTE_CARLO = "monte-carlo"


class NavigationModelKind(OptionEnum):
    """``[navigation] model``: inertial drift reset by GPS fixes, or bounded acoustic (LBL) fixes."""

    INS = "ins"
    LBL = "lbl"


class StartCorner(OptionEnum):
    """``[survey] start_corner``: the compass corner where the first transect starts."""

    SW = "sw"
    SE = "se"
    NW = "nw"
    NE = "ne"


class SonarLegs(OptionEnum):
    """``[optimizer] sonar_legs`` and ``--sonar-legs``: which legs the sonar looks from."""

    PARALLEL = "parallel"
    ALL = "all"
    LOGGED = "logged"


class SonarControl(OptionEnum):
    """``[payload] sonar_control``: how the mission switches the sonar's logging."""

    NONE = "none"
    RELAY = "relay"
    SERVO = "servo"


class AltitudeFrame(OptionEnum):
    """``[survey] altitude_frame``: items written as depths, or as heights above the seabed."""

    DEPTH = "depth"
    TERRAIN = "terrain"


class Objective(OptionEnum):
    """``[optimizer] objective``: the shortest mission meeting the requirement, or the paper's
    highest certainty."""

    TIME = "time"
    CERTAINTY = "certainty"


class MissionType(OptionEnum):
    """``--only`` of ``upload`` and ``download``: the MAVLink mission types a mission file holds."""

    MISSION = "mission"
    FENCE = "fence"
    RALLY = "rally"


class Severity(OptionEnum):
    """How bad a finding of the mission checker is."""

    ERROR = "error"
    WARNING = "warning"
