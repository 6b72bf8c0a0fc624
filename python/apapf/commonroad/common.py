"""What the CommonRoad modules share: the optional dependencies, reading a scenario
file, and the ego vehicle (CommonRoad vehicle type 2, BMW 320i)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from .. import InvalidInputError

#: CommonRoad vehicle type of the ego vehicle (2: BMW 320i).
VEHICLE_TYPE_ID = 2


def require_extra() -> None:
    try:
        import commonroad  # noqa: F401
        import shapely  # noqa: F401
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "apapf.commonroad needs the 'commonroad' extra: pip install 'apapf[commonroad]' (and shapely)"
        ) from e


def read_scenario(path: Path):
    """The ``(scenario, planning problems)`` of a CommonRoad XML file; a missing or
    unreadable file is an :class:`~apapf.InvalidInputError` naming it."""
    from commonroad.common.file_reader import CommonRoadFileReader

    if not path.is_file():
        raise InvalidInputError(f"{path}: no such CommonRoad scenario file")
    try:
        return CommonRoadFileReader(str(path)).open()
    except Exception as e:  # lxml syntax errors, missing elements (KeyError/AttributeError), bad numbers
        reason = str(e).strip().splitlines()[0] if str(e).strip() else type(e).__name__
        raise InvalidInputError(f"{path}: not a readable CommonRoad scenario: {type(e).__name__}: {reason}") from None


def shapely_of(shape: Any):
    """A CommonRoad shape as a shapely geometry (a shape group as the union of its shapes)."""
    from commonroad.geometry.shape import ShapeGroup
    from shapely.ops import unary_union

    if isinstance(shape, ShapeGroup):
        return unary_union([shapely_of(s) for s in shape.shapes])
    return shape.shapely_object


#: Speed profiles' acceleration and braking (m/s^2): apapf's comfortable defaults.
PROFILE_ACCEL, PROFILE_BRAKE = 2.0, 4.0


def _lateral_accel_limit(p) -> float:
    """Largest lateral acceleration a plan may use: CommonRoad's friction circle
    ``a_long^2 + (v^2 tan(delta) / L)^2 <= a_max^2`` checked at every state, with the
    profile's hardest acceleration or braking as ``a_long``, and a 5 % margin."""
    a_max = p.longitudinal.a_max
    return 0.95 * math.sqrt(a_max**2 - max(PROFILE_ACCEL, PROFILE_BRAKE) ** 2)


def _friction_steer_limit(p, speed: float) -> float:
    """Largest steering angle whose lateral acceleration ``v^2 tan(delta) / L`` stays
    within :func:`_lateral_accel_limit` at ``speed`` (the drivability checker rejects
    states outside the friction circle)."""
    return math.atan((p.a + p.b) * _lateral_accel_limit(p) / max(speed, 1e-9) ** 2)


#: The most a speed profile drives, as a multiple of the planning (start) speed.
PROFILE_SPEED_FACTOR = 1.25


def vehicle_parameters(speed: float, dt: float) -> dict[str, Any]:
    """The ego vehicle as an apapf vehicle dict: CommonRoad vehicle type 2 (BMW 320i)
    from commonroad-vehicle-models. Wheelbase is ``a + b``; the rear axle sits ``b``
    behind the centre, so the rear overhang is ``l / 2 - b``; the steering limit is the
    smaller of the mechanical one and the friction-circle one at ``speed``, and speed
    profiles (which may drive up to :data:`PROFILE_SPEED_FACTOR` times faster) keep
    the same lateral acceleration, slowing for the curves."""
    from vehiclemodels.parameters_vehicle2 import parameters_vehicle2

    p = parameters_vehicle2()
    return {
        "name": "bmw-320i (CommonRoad vehicle type 2)",
        "length": float(p.l),
        "width": float(p.w),
        "wheelbase": float(p.a + p.b),
        "rear_overhang": float(p.l / 2 - p.b),
        "max_steer": float(min(p.steering.max, -p.steering.min, _friction_steer_limit(p, speed))),
        "max_steer_rate": float(min(p.steering.v_max, -p.steering.v_min)),
        "speed": float(speed),
        "dt": float(dt),
        "max_speed": float(speed * PROFILE_SPEED_FACTOR),
        "max_accel": PROFILE_ACCEL,
        "max_brake": PROFILE_BRAKE,
        "max_lateral_accel": float(_lateral_accel_limit(p)),
    }


# ---------------------------------------------------------------------------
