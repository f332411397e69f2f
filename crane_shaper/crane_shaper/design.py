r"""Design frequency by drive mode, frequency bands from parameter uncertainty, shaper selector.

Design frequency (docs/design.md §3, linearized trolley-pendulum, paper 000 Eqs. 13-14):

* ``"force"``: the drive applies a force to a free trolley; the load pulls the trolley
  back, and the sway frequency is :math:`\omega = \sqrt{(M+m)\,g / (M L)}`
  (1.469 rad/s for M = 25 t, m = 30 t, L = 10 m).
* ``"speed"``: a stiff speed loop imposes the trolley motion; the load is a pendulum on a
  moving suspension point, :math:`\omega = \sqrt{g / L}` (0.990 rad/s at 10 m), whatever
  the masses.

A measured frequency (e.g. from a sway sensor's spectrum) overrides either.
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import dataclass
from typing import TYPE_CHECKING, Literal, TypedDict, cast

import numpy as np

from crane_common.shapers import (
    SHAPERS,
    get_spec,
    make_shaper,
    sway_frequency,
    validate_damping,
    validate_frequency,
)
from crane_common.validation import check_range

from .sensitivity import TOLERANCE_SLACK, insensitivity_band, worst_residual

DriveMode = Literal["force", "speed"]
DRIVE_MODES: tuple[str, ...] = ("force", "speed")
STANDARD_GRAVITY = 9.81  # [m/s^2], as paper 000 Table 1

if TYPE_CHECKING:

    class _ModelKeywords(TypedDict):
        """The keywords :func:`frequency_band` passes on to :func:`design_frequency`."""

        trolley_mass_kg: float | None
        gravity_m_s2: float


def validate_drive_mode(drive_mode: str) -> DriveMode:
    mode = str(drive_mode).strip().lower()
    if mode not in DRIVE_MODES:
        raise ValueError(f"drive_mode must be one of {', '.join(DRIVE_MODES)}, got {drive_mode!r}")
    return cast(DriveMode, mode)


def design_frequency(
    drive_mode: DriveMode,
    rope_length_m: float,
    *,
    trolley_mass_kg: float | None = None,
    payload_mass_kg: float | None = None,
    gravity_m_s2: float = STANDARD_GRAVITY,
    measured_frequency_rad_s: float | None = None,
) -> float:
    r"""Sway natural frequency [rad/s] the shaper must be tuned to.

    ``"speed"``: :math:`\sqrt{g/L}`; ``"force"``: :math:`\sqrt{(M+m) g/(M L)}` (needs both
    masses), both by :func:`crane_common.shapers.sway_frequency` once the inputs are
    validated. A non-None ``measured_frequency_rad_s`` is validated and returned instead.
    """
    mode = validate_drive_mode(drive_mode)
    if measured_frequency_rad_s is not None:
        return validate_frequency(measured_frequency_rad_s, "measured_frequency_rad_s")
    length = check_range("rope_length_m", rope_length_m, 0.0, low_open=True, unit="m")
    g = check_range("gravity_m_s2", gravity_m_s2, 0.0, low_open=True, unit="m/s^2")
    if mode == "speed":
        return sway_frequency(length, g)
    if trolley_mass_kg is None or payload_mass_kg is None:
        raise ValueError("drive_mode 'force' needs trolley_mass_kg and payload_mass_kg")
    big_m = check_range("trolley_mass_kg", trolley_mass_kg, 0.0, low_open=True, unit="kg")
    small_m = check_range("payload_mass_kg", payload_mass_kg, 0.0, unit="kg")
    return sway_frequency(length, g, axis_mass_kg=big_m, payload_mass_kg=small_m)


@dataclass(frozen=True)
class FrequencyBand:
    """A band of possible sway frequencies [rad/s] with its nominal value."""

    low_rad_s: float
    nominal_rad_s: float
    high_rad_s: float

    def __post_init__(self) -> None:
        for name in ("low_rad_s", "nominal_rad_s", "high_rad_s"):
            validate_frequency(getattr(self, name), name)
        if not self.low_rad_s <= self.nominal_rad_s <= self.high_rad_s:
            raise ValueError(
                f"FrequencyBand needs low_rad_s <= nominal_rad_s <= high_rad_s, got "
                f"{self.low_rad_s}, {self.nominal_rad_s}, {self.high_rad_s}"
            )

    @property
    def relative_width(self) -> float:
        """(high - low) / nominal."""
        return (self.high_rad_s - self.low_rad_s) / self.nominal_rad_s


def frequency_band(
    drive_mode: DriveMode,
    rope_length_m: float,
    *,
    rope_tolerance: float = 0.05,
    mass_tolerance: float = 0.05,
    trolley_mass_kg: float | None = None,
    payload_mass_kg: float | None = None,
    gravity_m_s2: float = STANDARD_GRAVITY,
) -> FrequencyBand:
    r"""Frequency band from the rope length and payload mass known within +-tolerance.

    The frequency falls with the rope length and (force mode) rises with the payload mass,
    so the band edges are at :math:`L(1 \pm \delta_L)`, :math:`m(1 \mp \delta_m)`. In speed
    mode the mass does not enter (``mass_tolerance`` is ignored).
    """
    for name, value in (("rope_tolerance", rope_tolerance), ("mass_tolerance", mass_tolerance)):
        check_range(name, value, 0.0, 1.0, high_open=True)
    mode = validate_drive_mode(drive_mode)
    length = check_range("rope_length_m", rope_length_m, 0.0, low_open=True, unit="m")
    kw: _ModelKeywords = {"trolley_mass_kg": trolley_mass_kg, "gravity_m_s2": gravity_m_s2}

    def omega(length_factor: float, mass_factor: float) -> float:
        mass = None if payload_mass_kg is None else payload_mass_kg * mass_factor
        return design_frequency(mode, length * length_factor, payload_mass_kg=mass, **kw)

    dl, dm = float(rope_tolerance), float(mass_tolerance)
    if mode == "speed":
        dm = 0.0
    return FrequencyBand(omega(1.0 + dl, 1.0 - dm), omega(1.0, 1.0), omega(1.0 - dl, 1.0 + dm))


@dataclass(frozen=True)
class ShaperChoice:
    """Result of :func:`select_shaper`.

    ``design_frequency_rad_s`` is where the shaper is tuned; ``frequency_scale`` is that over
    the band's nominal frequency (1 when designed at the nominal; apply it to the live
    frequency if a filter is to keep the same placement). ``worst_residual`` is the largest
    residual over the band (fraction).
    """

    kind: str
    design_frequency_rad_s: float
    frequency_scale: float
    amplitudes: np.ndarray
    times_s: np.ndarray
    duration_s: float
    worst_residual: float


def select_shaper(
    band: FrequencyBand,
    damping_ratio: float = 0.0,
    tolerance: float = 0.05,
    kinds: Iterable[str] | None = None,
    design_at: Literal["nominal", "optimal"] = "nominal",
) -> ShaperChoice:
    """Shortest shaper (by duration) keeping the residual <= ``tolerance`` over ``band``.

    Parameters
    ----------
    band : FrequencyBand
        E.g. from :func:`frequency_band`.
    damping_ratio : float
        Sway damping ratio the shapers are designed for.
    tolerance : float
        Largest acceptable residual vibration (fraction; 0.05 = 5 %).
    kinds : iterable of str, optional
        Candidate kinds (default: every kind of the table).
    design_at : {"nominal", "optimal"}
        ``"nominal"`` tunes every candidate to the band's nominal frequency. ``"optimal"``
        tunes each to the highest frequency (hence the shortest shaper) whose insensitive
        band still covers ``band``: :math:`\\omega_{design} = \\omega_{low}/r_{low}`, valid
        when :math:`\\omega_{high}/\\omega_{design} \\le r_{high}` (V depends only on the
        ratio to the design frequency).

    Raises
    ------
    ValueError
        If no candidate meets the tolerance over the band.
    """
    zeta = float(damping_ratio)
    tol = check_range("tolerance", tolerance, 0.0, 1.0, low_open=True, high_open=True)
    if design_at not in ("nominal", "optimal"):
        raise ValueError(f"design_at must be 'nominal' or 'optimal', got {design_at!r}")
    names = list(SHAPERS) if kinds is None else [get_spec(k).name for k in kinds]
    best: ShaperChoice | None = None
    for name in names:
        spec = get_spec(name)
        if zeta > spec.max_damping_ratio:
            continue
        validate_damping(zeta, spec.max_damping_ratio)
        omega = band.nominal_rad_s
        if design_at == "optimal":
            unit_a, unit_t = make_shaper(name, band.nominal_rad_s, zeta)
            edges = insensitivity_band(unit_a, unit_t, band.nominal_rad_s, zeta, tol)
            if edges.width <= 0.0:
                continue
            omega = min(band.low_rad_s / edges.low_ratio, band.high_rad_s)
            if band.high_rad_s / omega > edges.high_ratio * (1.0 + 1e-12):
                continue
        a, t = make_shaper(name, omega, zeta)
        worst = worst_residual(a, t, band.low_rad_s, band.high_rad_s, zeta)
        if worst > tol * (1.0 + TOLERANCE_SLACK) + 1e-12:
            continue
        choice = ShaperChoice(name, omega, omega / band.nominal_rad_s, a, t, float(t[-1]), worst)
        if best is None or (choice.duration_s, choice.worst_residual) < (
            best.duration_s,
            best.worst_residual,
        ):
            best = choice
    if best is None:
        raise ValueError(
            f"no shaper of {names} keeps the residual <= {tol:g} over "
            f"[{band.low_rad_s:.4g}, {band.high_rad_s:.4g}] rad/s "
            f"(relative width {band.relative_width:.3g}); widen the tolerance"
        )
    return best
