r"""The sway frequency and the impulse-shaper table, the one home of both for every stage.

In the style of Klipper's ``klippy/extras/shaper_defs.py``: every shaper is a function

    ``f(natural_frequency_rad_s, damping_ratio) -> (amplitudes, times_s)``

and one table :data:`SHAPERS` maps the kind name to the function and its limits. The
shaper stage (``crane_shaper.shapers`` re-exports this module), the drive's shaped stops
(``crane_drive.shaped_ramp``), the planner's robust taps and the plant's linearized mode
(``crane_sim.model.natural_frequency``) all take the frequency and the impulses from here,
so no stage imports another for them.

Conventions
-----------
* ``natural_frequency_rad_s`` is the *undamped* natural frequency :math:`\omega_n` in rad/s
  (for a crane pendulum :math:`\sqrt{g/L}` or :math:`\sqrt{(M+m) g / (M L)}`, see
  :func:`sway_frequency`), ``damping_ratio`` is :math:`\zeta` (dimensionless).
* The damped frequency is :math:`\omega_d = \omega_n \sqrt{1-\zeta^2}` and the damped period
  :math:`T_d = 2\pi/\omega_d`.
* Amplitudes are positive and sum to one, the first time is zero, times are ascending.

Construction (one rule for the whole family)
--------------------------------------------
Each shaper is an *undamped prototype*: amplitudes :math:`a_j` and impulse phases
:math:`\theta_j` (radians of the oscillation, e.g. :math:`\pi` for a half period), which
cancel the vector sum :math:`\sum_j a_j e^{i\theta_j}` at the design frequency (or set it to
the tolerance for the one- and three-hump EI). Damping is added by the standard
transformation (Singer & Seering 1990; Singhose et al.)

.. math::

    t_j = \theta_j / \omega_d, \qquad
    A_j = \frac{a_j e^{-\zeta\omega_n t_j}}{\sum_k a_k e^{-\zeta\omega_n t_k}},

which cancels the factor :math:`e^{\zeta\omega_n t_j}` of the Singer-Seering sum exactly:
the damped residual at the design frequency is the undamped prototype's times
:math:`e^{-\zeta\omega_n t_N} / \sum_k a_k e^{-\zeta\omega_n t_k} \le 1`, so every zero
stays a zero.
For ZV, ZVD and ZVDD this *is* the closed form, e.g. ZVD

.. math:: A = [1, 2K, K^2]/(1+K)^2, \quad t = [0, T_d/2, T_d], \quad
          K = \exp(-\zeta\pi/\sqrt{1-\zeta^2})

(docs/design.md §3: the amplitudes printed in paper 000, Eqs. 32-33, do not sum to one).

Shapers
-------
``none``
    A single unit impulse at zero (no shaping).
``zv``, ``zvd``, ``zvdd`` and :func:`zv_dn_shaper` (ZV-D^n)
    Binomial amplitudes :math:`\binom{n+1}{j} K^j / (1+K)^{n+1}` at :math:`j T_d/2`,
    :math:`j = 0..n+1` (Singer & Seering 1990): the residual and its first ``n`` frequency
    derivatives vanish at the design frequency.
``mzv``
    The three-impulse "modified ZV" shaper as used by Klipper (``get_mzv_shaper`` with its
    default ``n=3, t=0.75``, identical to Klipper's earlier closed form): impulses at
    :math:`0, 3T_d/8, 3T_d/4` (phase spacing :math:`3\pi/4`) with undamped amplitudes
    :math:`[1-1/\sqrt2,\ \sqrt2-1,\ 1-1/\sqrt2]`. It is a vector-diagram shaper
    (Singhose, Seering & Singer 1994) with zeros at the design frequency and at 5/3 of it;
    duration 0.75 of a period, between ZV (0.5) and ZVD (1.0). (The other "modified" shaper
    of the literature, three equal impulses spaced :math:`T/3`, is longer, 2/3 of a period,
    and less insensitive; it is not this one.)
``ei``
    Extra-insensitive (Singer, Seering & Singhose), undamped closed form at the vibration
    tolerance :math:`V` (here 5 %): :math:`[(1+V)/4, (1-V)/2, (1+V)/4]` at
    :math:`0, T/2, T`. By definition the residual at the design frequency is *V* (the hump
    of the curve sits there) and zero on either side; insensitivity 0.40.
``ei2``
    Two-hump EI, undamped closed form (Singhose, Porter, Tuttle & Singer 1997):
    :math:`X = (V^2(\sqrt{1-V^2}+1))^{1/3}`, :math:`A_1 = (3X^2+2X+3V^2)/(16X)`,
    :math:`A = [A_1, 1/2-A_1, 1/2-A_1, A_1]` at :math:`0, T/2, T, 3T/2`. Zero at the design
    frequency, two humps of height V; insensitivity 0.72.
``ei3``
    Three-hump EI, undamped closed form (same source):
    :math:`A_1 = (1+3V+2\sqrt{2V(V+1)})/16`, :math:`A_2 = (1-V)/4`,
    :math:`A_3 = 1-2(A_1+A_2)`, :math:`A = [A_1, A_2, A_3, A_2, A_1]` at :math:`jT/2`,
    :math:`j = 0..4`. Residual V at the design frequency (the middle hump); insensitivity
    0.96.

For the EI family the damping transformation keeps the zeros exact (and the design-frequency
value of EI and EI3 at or below V, by the factor above), but the humps drift from V as
damping grows (Singhose's damped curve fits avoid that); the damping limits in
:data:`SHAPERS` are set where the worst residual over the undamped insensitive band stays
within 1.25 V (checked in the tests). Crane sway damping is well below 0.05.

Limits
------
``min_frequency_rad_s`` is the frequency at which the shaper (undamped) lasts
:data:`MAX_SHAPER_DURATION_S` (60 s), the history the online filter is meant to hold;
at the longest crane rope (50 m, 0.44 rad/s) the longest shaper, EI3, lasts 28 s.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from crane_common.validation import check_range

#: Vibration tolerance of the EI family [fraction of the unshaped residual].
EI_VIBRATION_TOLERANCE = 0.05
#: Longest shaper the limits admit [s]; sets ``min_frequency_rad_s`` of every entry.
MAX_SHAPER_DURATION_S = 60.0

ShaperFunction = Callable[[float, float], tuple[np.ndarray, np.ndarray]]


# --------------------------------------------------------------------------- frequency
def sway_frequency(
    rope_length_m: float,
    gravity_m_s2: float,
    *,
    axis_mass_kg: float | None = None,
    payload_mass_kg: float | None = None,
) -> float:
    r"""Undamped linearized sway frequency of the load [rad/s].

    Held suspension point (a stiff speed loop imposes the trolley's motion), no masses:

    .. math:: \omega = \sqrt{g / L}

    Force-driven (free) suspension point of mass :math:`M_a` carrying the payload :math:`m`
    (paper 000 Eq. 13, docs/design.md §3):

    .. math:: \omega = \sqrt{\frac{(M_a + m)\, g}{M_a L}}

    computed in exactly this order, ``sqrt((M_a + m) * g / (M_a * L))``, which every former
    copy used, so every caller keeps its bits.

    Parameters
    ----------
    rope_length_m : float
        Rope length :math:`L` [m], suspension point to the load's centre of mass; > 0.
    gravity_m_s2 : float
        Gravitational acceleration :math:`g` [m/s^2]; > 0.
    axis_mass_kg : float, optional
        Moving mass :math:`M_a` of the axis without the payload [kg] (the trolley for the
        trolley axis, gantry plus trolley for the gantry axis). None: held suspension point.
    payload_mass_kg : float, optional
        Payload mass :math:`m` [kg]; given exactly when ``axis_mass_kg`` is.

    Returns
    -------
    float
        :math:`\omega` [rad/s].

    Raises
    ------
    ValueError
        If only one of the two masses is given. The values themselves are not checked here
        (this runs every control step); callers validate them at the door.

    Examples
    --------
    The Panamax crane of paper 000 (M = 25 t, m = 30 t) at a 10 m rope:

    >>> round(sway_frequency(10.0, 9.81), 4)  # speed loop: the pendulum
    0.9905
    >>> round(sway_frequency(10.0, 9.81, axis_mass_kg=25e3, payload_mass_kg=30e3), 4)
    1.4691
    """
    if axis_mass_kg is None and payload_mass_kg is None:
        return math.sqrt(gravity_m_s2 / rope_length_m)
    if axis_mass_kg is None or payload_mass_kg is None:
        raise ValueError("sway_frequency needs both axis_mass_kg and payload_mass_kg, or neither")
    return math.sqrt(
        (axis_mass_kg + payload_mass_kg) * gravity_m_s2 / (axis_mass_kg * rope_length_m)
    )


# --------------------------------------------------------------------------- validation
def validate_frequency(
    natural_frequency_rad_s: float, name: str = "natural_frequency_rad_s", minimum: float = 0.0
) -> float:
    """Return the frequency as float; raise ValueError unless finite and > 0 and >= ``minimum``.

    Examples
    --------
    >>> validate_frequency(1.5)
    1.5
    """
    if minimum > 0.0:
        return check_range(name, natural_frequency_rad_s, minimum, unit="rad/s")
    return check_range(name, natural_frequency_rad_s, 0.0, low_open=True, unit="rad/s")


def validate_damping(
    damping_ratio: float, max_damping_ratio: float = 0.99, name: str = "damping_ratio"
) -> float:
    """Return the damping ratio as float; raise ValueError unless in [0, max_damping_ratio].

    Examples
    --------
    >>> validate_damping(0.05, 0.9)
    0.05
    """
    return check_range(name, damping_ratio, 0.0, max_damping_ratio)


# --------------------------------------------------------------------------- construction
def _from_prototype(
    amplitudes: np.ndarray,
    phases_rad: np.ndarray,
    natural_frequency_rad_s: float,
    damping_ratio: float,
) -> tuple[np.ndarray, np.ndarray]:
    r"""Damp and time an undamped prototype (see the module docstring).

    ``phases_rad`` are :math:`\theta_j = \omega_d t_j`; returns ``(A, t)`` with
    :math:`t_j = \theta_j/\omega_d` and :math:`A_j \propto a_j e^{-\zeta\omega_n t_j}`.
    """
    omega_n = natural_frequency_rad_s
    zeta = damping_ratio
    omega_d = omega_n * math.sqrt(1.0 - zeta * zeta)
    times = np.asarray(phases_rad, dtype=float) / omega_d
    weights = np.asarray(amplitudes, dtype=float) * np.exp(-zeta * omega_n * times)
    return weights / weights.sum(), times


def none_shaper(
    natural_frequency_rad_s: float, damping_ratio: float
) -> tuple[np.ndarray, np.ndarray]:
    """No shaping: a single unit impulse at t = 0 (the arguments are validated, unused)."""
    del natural_frequency_rad_s, damping_ratio
    return np.array([1.0]), np.array([0.0])


def zv_dn_shaper(
    natural_frequency_rad_s: float, damping_ratio: float, derivatives: int
) -> tuple[np.ndarray, np.ndarray]:
    r"""General ZV-D^n shaper: n = ``derivatives`` (0 ZV, 1 ZVD, 2 ZVDD, ...).

    :math:`A_j = \binom{n+1}{j} K^j / (1+K)^{n+1}`, :math:`t_j = j\,T_d/2`, j = 0..n+1,
    :math:`K = \exp(-\zeta\pi/\sqrt{1-\zeta^2})` (the residual is the n+1-th power of the
    ZV residual, so it and its first n derivatives in frequency vanish at the design point).
    """
    if isinstance(derivatives, bool) or int(derivatives) != derivatives or derivatives < 0:
        raise ValueError(f"derivatives must be an integer >= 0, got {derivatives!r}")
    n = int(derivatives)
    j = np.arange(n + 2)
    binomial = np.array([math.comb(n + 1, int(k)) for k in j], dtype=float)
    return _from_prototype(binomial, j * math.pi, natural_frequency_rad_s, damping_ratio)


def zv_shaper(
    natural_frequency_rad_s: float, damping_ratio: float
) -> tuple[np.ndarray, np.ndarray]:
    r"""ZV, the zero-vibration impulse pair: :math:`[1, K]/(1+K)` at :math:`[0, T_d/2]`.

    .. math:: K = e^{-\zeta\pi/\sqrt{1-\zeta^2}}, \qquad
              T_d/2 = \pi / \omega_d, \qquad \omega_d = \omega_n\sqrt{1-\zeta^2}

    Parameters
    ----------
    natural_frequency_rad_s : float
        Undamped design frequency :math:`\omega_n` [rad/s], e.g. :func:`sway_frequency`.
    damping_ratio : float
        :math:`\zeta` [1], in [0, 1). Not validated here (the table's entry does that).

    Returns
    -------
    amplitudes, times_s : numpy.ndarray
        Two amplitudes [1] summing to one and their times [s].

    Examples
    --------
    >>> a, t = zv_shaper(1.0, 0.0)
    >>> a.tolist(), round(float(t[1]), 6)
    ([0.5, 0.5], 3.141593)
    """
    return zv_dn_shaper(natural_frequency_rad_s, damping_ratio, 0)


def zvd_shaper(
    natural_frequency_rad_s: float, damping_ratio: float
) -> tuple[np.ndarray, np.ndarray]:
    """ZVD: [1, 2K, K^2]/(1+K)^2 at [0, T_d/2, T_d]."""
    return zv_dn_shaper(natural_frequency_rad_s, damping_ratio, 1)


def zvdd_shaper(
    natural_frequency_rad_s: float, damping_ratio: float
) -> tuple[np.ndarray, np.ndarray]:
    """ZVDD: [1, 3K, 3K^2, K^3]/(1+K)^3 at [0, T_d/2, T_d, 3T_d/2]."""
    return zv_dn_shaper(natural_frequency_rad_s, damping_ratio, 2)


def mzv_shaper(
    natural_frequency_rad_s: float, damping_ratio: float
) -> tuple[np.ndarray, np.ndarray]:
    r"""MZV (Klipper's): :math:`[1-1/\sqrt2, \sqrt2-1, 1-1/\sqrt2]` at :math:`0, 3T_d/8, 3T_d/4`."""
    a1 = 1.0 - 1.0 / math.sqrt(2.0)
    prototype = np.array([a1, math.sqrt(2.0) - 1.0, a1])
    phases = np.array([0.0, 0.75 * math.pi, 1.5 * math.pi])
    return _from_prototype(prototype, phases, natural_frequency_rad_s, damping_ratio)


def ei_shaper(
    natural_frequency_rad_s: float,
    damping_ratio: float,
    vibration_tolerance: float = EI_VIBRATION_TOLERANCE,
) -> tuple[np.ndarray, np.ndarray]:
    """EI: [(1+V)/4, (1-V)/2, (1+V)/4] at [0, T_d/2, T_d] (residual V at the design point)."""
    v = _validate_tolerance(vibration_tolerance)
    prototype = np.array([(1.0 + v) / 4.0, (1.0 - v) / 2.0, (1.0 + v) / 4.0])
    return _from_prototype(
        prototype, np.arange(3) * math.pi, natural_frequency_rad_s, damping_ratio
    )


def ei2_shaper(
    natural_frequency_rad_s: float,
    damping_ratio: float,
    vibration_tolerance: float = EI_VIBRATION_TOLERANCE,
) -> tuple[np.ndarray, np.ndarray]:
    """Two-hump EI, four impulses at j T_d/2 (closed form, see the module docstring)."""
    v = _validate_tolerance(vibration_tolerance)
    x = (v * v * (math.sqrt(1.0 - v * v) + 1.0)) ** (1.0 / 3.0)
    a1 = (3.0 * x * x + 2.0 * x + 3.0 * v * v) / (16.0 * x)
    prototype = np.array([a1, 0.5 - a1, 0.5 - a1, a1])
    return _from_prototype(
        prototype, np.arange(4) * math.pi, natural_frequency_rad_s, damping_ratio
    )


def ei3_shaper(
    natural_frequency_rad_s: float,
    damping_ratio: float,
    vibration_tolerance: float = EI_VIBRATION_TOLERANCE,
) -> tuple[np.ndarray, np.ndarray]:
    """Three-hump EI, five impulses at j T_d/2 (closed form, see the module docstring)."""
    v = _validate_tolerance(vibration_tolerance)
    a1 = (1.0 + 3.0 * v + 2.0 * math.sqrt(2.0 * v * (v + 1.0))) / 16.0
    a2 = (1.0 - v) / 4.0
    prototype = np.array([a1, a2, 1.0 - 2.0 * (a1 + a2), a2, a1])
    return _from_prototype(
        prototype, np.arange(5) * math.pi, natural_frequency_rad_s, damping_ratio
    )


def _validate_tolerance(vibration_tolerance: float) -> float:
    return check_range(
        "vibration_tolerance", vibration_tolerance, 0.0, 0.25, low_open=True, high_open=True
    )


# --------------------------------------------------------------------------- the table
@dataclass(frozen=True)
class ShaperSpec:
    """One entry of :data:`SHAPERS`.

    Attributes
    ----------
    name : str
        Kind name as used by parameters and ``--shaper``.
    function : ShaperFunction
        ``(natural_frequency_rad_s, damping_ratio) -> (amplitudes, times_s)``.
    max_damping_ratio : float
        Valid damping range is ``[0, max_damping_ratio]``.
    min_frequency_rad_s : float
        Lowest design frequency [rad/s] (shaper duration <= ``MAX_SHAPER_DURATION_S``).
    duration_periods : float
        Undamped duration in periods of the design frequency (for ordering by length).
    description : str
        One line for humans.
    """

    name: str
    function: ShaperFunction
    max_damping_ratio: float
    min_frequency_rad_s: float
    duration_periods: float
    description: str

    def __call__(
        self, natural_frequency_rad_s: float, damping_ratio: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Validate the arguments against this entry's limits and build the shaper."""
        omega = validate_frequency(natural_frequency_rad_s, minimum=self.min_frequency_rad_s)
        zeta = validate_damping(damping_ratio, self.max_damping_ratio)
        return self.function(omega, zeta)


def _spec(
    name: str, function: ShaperFunction, max_damping: float, periods: float, description: str
) -> ShaperSpec:
    # min frequency: the shaper (undamped) lasts MAX_SHAPER_DURATION_S; "none" lasts 0 s.
    min_freq = max(2.0 * math.pi * periods / MAX_SHAPER_DURATION_S, 1e-3)
    return ShaperSpec(name, function, max_damping, min_freq, periods, description)


#: kind name -> entry. Ordered by duration.
SHAPERS: dict[str, ShaperSpec] = {
    s.name: s
    for s in (
        _spec("none", none_shaper, 0.99, 0.0, "no shaping, a unit impulse"),
        _spec("zv", zv_shaper, 0.9, 0.5, "zero vibration, 2 impulses"),
        _spec("mzv", mzv_shaper, 0.9, 0.75, "modified ZV (Klipper), 3 impulses over 3/4 T"),
        _spec("zvd", zvd_shaper, 0.9, 1.0, "ZV + derivative, 3 impulses"),
        _spec("ei", ei_shaper, 0.3, 1.0, "extra-insensitive at 5 %, 3 impulses"),
        _spec("zvdd", zvdd_shaper, 0.9, 1.5, "ZV + 2 derivatives, 4 impulses"),
        _spec("ei2", ei2_shaper, 0.2, 1.5, "two-hump EI at 5 %, 4 impulses"),
        _spec("ei3", ei3_shaper, 0.15, 2.0, "three-hump EI at 5 %, 5 impulses"),
    )
}

#: The kind names, for parameter validation.
SHAPER_KINDS: tuple[str, ...] = tuple(SHAPERS)


def get_spec(kind: str) -> ShaperSpec:
    """Return the table entry of ``kind``; ValueError naming the valid kinds otherwise."""
    try:
        return SHAPERS[str(kind).strip().lower()]
    except KeyError:
        raise ValueError(
            f"shaper kind must be one of {', '.join(SHAPER_KINDS)}, got {kind!r}"
        ) from None


def make_shaper(
    kind: str, natural_frequency_rad_s: float, damping_ratio: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    r"""Amplitudes and times of shaper ``kind``, validated against its entry's limits.

    Parameters
    ----------
    kind : str
        A key of :data:`SHAPERS` (case and surrounding blanks ignored).
    natural_frequency_rad_s : float
        Undamped design frequency :math:`\omega_n` [rad/s], at least the entry's
        ``min_frequency_rad_s``.
    damping_ratio : float
        :math:`\zeta` [1], in [0, the entry's ``max_damping_ratio``].

    Returns
    -------
    amplitudes, times_s : numpy.ndarray
        Impulse amplitudes [1] (sum one) and times [s] (first zero, ascending).

    Raises
    ------
    ValueError
        For an unknown kind or a frequency or damping outside the entry's limits.

    Examples
    --------
    ZVD at the pendulum of a 10 m rope, :math:`\sqrt{g/L}`:

    >>> a, t = make_shaper("zvd", sway_frequency(10.0, 9.81))
    >>> a.tolist(), [round(float(x), 3) for x in t]
    ([0.25, 0.5, 0.25], [0.0, 3.172, 6.344])
    """
    return get_spec(kind)(natural_frequency_rad_s, damping_ratio)


def shaper_phases(kind: str, damping_ratio: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    r"""Frequency-free form: amplitudes and impulse phases :math:`\omega_n t_j` [rad].

    The times of ``kind`` at any :math:`\omega_n` are these phases divided by
    :math:`\omega_n` (or multiplied by :math:`1/\omega_n`, e.g. :math:`\sqrt{L/g}`); the
    amplitudes do not depend on the frequency. The online filter uses this form so that it
    can retune the timing live, the planner's robust taps to time them at any rope.

    Parameters
    ----------
    kind : str
        A key of :data:`SHAPERS`.
    damping_ratio : float
        :math:`\zeta` [1], in [0, the entry's ``max_damping_ratio``].

    Returns
    -------
    amplitudes, phases_rad : numpy.ndarray
        Amplitudes [1] and phases :math:`\omega_n t_j` [rad].

    Examples
    --------
    >>> a, phases = shaper_phases("zv")
    >>> a.tolist(), (phases / math.pi).tolist()
    ([0.5, 0.5], [0.0, 1.0])
    """
    spec = get_spec(kind)
    zeta = validate_damping(damping_ratio, spec.max_damping_ratio)
    return spec.function(1.0, zeta)


def shaper_duration(kind: str, natural_frequency_rad_s: float, damping_ratio: float = 0.0) -> float:
    """Time of the last impulse [s]."""
    return float(make_shaper(kind, natural_frequency_rad_s, damping_ratio)[1][-1])
