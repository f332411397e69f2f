"""The impulse-shaper table, re-exported from its one home, :mod:`crane_common.shapers`.

The table moved to ``crane_common`` so the drive, the planner and the plant take the same
impulses and sway frequency without importing this stage; this module keeps the names the
shaper stage, its tests, the bench and the bringup import.
"""

from __future__ import annotations

from crane_common.shapers import (
    EI_VIBRATION_TOLERANCE,
    MAX_SHAPER_DURATION_S,
    SHAPER_KINDS,
    SHAPERS,
    ShaperFunction,
    ShaperSpec,
    ei2_shaper,
    ei3_shaper,
    ei_shaper,
    get_spec,
    make_shaper,
    mzv_shaper,
    none_shaper,
    shaper_duration,
    shaper_phases,
    sway_frequency,
    validate_damping,
    validate_frequency,
    zv_dn_shaper,
    zv_shaper,
    zvd_shaper,
    zvdd_shaper,
)

__all__ = [
    "EI_VIBRATION_TOLERANCE",
    "MAX_SHAPER_DURATION_S",
    "SHAPERS",
    "SHAPER_KINDS",
    "ShaperFunction",
    "ShaperSpec",
    "ei2_shaper",
    "ei3_shaper",
    "ei_shaper",
    "get_spec",
    "make_shaper",
    "mzv_shaper",
    "none_shaper",
    "shaper_duration",
    "shaper_phases",
    "sway_frequency",
    "validate_damping",
    "validate_frequency",
    "zv_dn_shaper",
    "zv_shaper",
    "zvd_shaper",
    "zvdd_shaper",
]
