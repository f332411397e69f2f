"""The one range validator of the cores: a value checked against an interval, with the reason.

Every core validates its parameters at the door (docs/design.md §2) with these two forms of
one rule: :func:`check_range` raises, :func:`range_reason` returns the reason (for a node
that answers a parameter change with it). The ROS parameter specs
(:class:`crane_common.params.ParamSpec`) keep their own wording, which users and the
bringup's tests read.
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any, TypeVar

T = TypeVar("T")


def _bound(x: float) -> str:
    return f"{x:g}"  # 'inf' / '-inf' for the open ends


def range_reason(
    name: str,
    value: Any,
    low: float = -math.inf,
    high: float = math.inf,
    *,
    low_open: bool = False,
    high_open: bool = False,
    allow_inf: bool = False,
    integer: bool = False,
    unit: str = "",
) -> str | None:
    r"""Why ``value`` is not in the allowed range, or None when it is.

    The allowed set is the interval from ``low`` to ``high``, each end closed unless its
    ``*_open`` flag is set: e.g. :math:`(0, \infty]` for ``low=0, low_open=True``. NaN is
    never allowed, :math:`\pm\infty` only with ``allow_inf``; booleans and strings are not
    numbers (numpy scalars are).

    Parameters
    ----------
    name : str
        The parameter's name, first in the reason.
    value : Any
        The proposed value; anything ``float()`` accepts, except a bool or a string, is a
        number.
    low, high : float
        Bounds of the interval, in the value's unit.
    low_open, high_open : bool
        Make that bound strict.
    allow_inf : bool
        Admit an infinite value within the bounds (a "no limit" setting).
    integer : bool
        Admit only integers (``int``, not ``bool``).
    unit : str
        Unit appended to the allowed range in the reason, e.g. ``"m/s"``.

    Returns
    -------
    str or None
        ``"<name>=<value> is out of range; allowed range [low, high] <unit>"`` (or "is not a
        number" / "must be finite" / "must be an integer"), None for an allowed value.

    Examples
    --------
    >>> range_reason("rope_length_m", 10.0, 0.0, low_open=True) is None
    True
    >>> range_reason("rope_length_m", -1.0, 0.0, low_open=True, unit="m")
    'rope_length_m=-1.0 is out of range; allowed range (0, inf] m'
    >>> range_reason("damping_ratio", math.nan, 0.0, 1.0, high_open=True)
    'damping_ratio=nan must be finite; allowed range [0, 1)'
    """
    # the checks first, the text only for a refusal: the cores call this every control step
    if isinstance(value, bool | str | bytes):  # float() would take "3.0"; True is no number
        problem = "is not a number"
    elif integer and not isinstance(value, int):
        problem = "must be an integer"
    else:
        try:
            v = float(value)
        except (TypeError, ValueError):
            problem = "is not a number"
        else:
            if math.isnan(v) or (math.isinf(v) and not allow_inf):
                problem = "must be finite"
            elif (v <= low if low_open else v < low) or (v >= high if high_open else v > high):
                problem = "is out of range"
            else:
                return None
    lo = "(" if low_open else "["
    hi = ")" if high_open else "]"
    allowed = f"{lo}{_bound(low)}, {_bound(high)}{hi}" + (f" {unit}" if unit else "")
    return f"{name}={value!r} {problem}; allowed range {allowed}"


def check_range(
    name: str,
    value: Any,
    low: float = -math.inf,
    high: float = math.inf,
    *,
    low_open: bool = False,
    high_open: bool = False,
    allow_inf: bool = False,
    unit: str = "",
) -> float:
    """Return ``float(value)``; raise ``ValueError`` with :func:`range_reason` if not allowed.

    Parameters are those of :func:`range_reason`.

    Raises
    ------
    ValueError
        Naming ``name``, ``value`` and the allowed range.

    Examples
    --------
    >>> check_range("omega_rad_s", 1.5, 0.0, low_open=True)
    1.5
    >>> check_range("omega_rad_s", 0.0, 0.0, low_open=True)
    Traceback (most recent call last):
    ...
    ValueError: omega_rad_s=0.0 is out of range; allowed range (0, inf]
    """
    reason = range_reason(
        name,
        value,
        low,
        high,
        low_open=low_open,
        high_open=high_open,
        allow_inf=allow_inf,
        unit=unit,
    )
    if reason is not None:
        raise ValueError(reason)
    return float(value)


def replace_checked(obj: T, **changes: Any) -> T:
    """Return a copy of the frozen dataclass ``obj`` with ``changes``, validated.

    ``dataclasses.replace`` re-runs ``__post_init__``, so every field is checked again; an
    unknown field name is reported as a ``ValueError`` too (a live parameter change from a
    node should fail the same way whatever is wrong with it).

    Examples
    --------
    >>> @dataclasses.dataclass(frozen=True)
    ... class Limits:
    ...     speed_m_s: float = 2.0
    ...     def __post_init__(self):
    ...         check_range("speed_m_s", self.speed_m_s, 0.0, low_open=True)
    >>> replace_checked(Limits(), speed_m_s=1.0)
    Limits(speed_m_s=1.0)
    >>> replace_checked(Limits(), speed=1.0)
    Traceback (most recent call last):
    ...
    ValueError: unknown parameter(s) ['speed'] for Limits; known: ['speed_m_s']
    """
    names = {f.name for f in dataclasses.fields(obj)}  # type: ignore[arg-type]
    unknown = sorted(set(changes) - names)
    if unknown:
        raise ValueError(
            f"unknown parameter(s) {unknown} for {type(obj).__name__}; known: {sorted(names)}"
        )
    return dataclasses.replace(obj, **changes)  # type: ignore[type-var]
