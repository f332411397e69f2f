"""Metrics on synthetic signals whose answers are known in closed form."""

from __future__ import annotations

import doctest
import json
import math
from pathlib import Path

import numpy as np
import pytest

from crane_bringup import metrics
from crane_bringup.metrics import RunArrays, phase_metrics, settling_time, sway_period, to_json

T = np.linspace(0.0, 30.0, 3001)  # 100 Hz


def _run(sway: np.ndarray, rope_m: float = 20.0) -> RunArrays:
    zero = np.zeros_like(T)
    return RunArrays(T, zero, zero, zero, np.full_like(T, rope_m), sway, zero, zero, zero)


def test_a_load_still_swinging_has_not_settled_though_its_last_sample_is_inside():
    # paper-000 unshaped: 0.0646 rad swinging, the phase ending at a zero crossing; the old
    # definition (last sample inside the band) printed "settle 29.94 s"
    period = sway_period(20.0)
    sway = 0.0646 * np.sin(2 * math.pi * (T - 30.0) / period)
    assert abs(sway[-1]) < 0.01
    assert settling_time(T, np.abs(sway), 0.01, hold_s=period) is None
    assert phase_metrics(_run(sway), 0.0, 30.0)["settling_time_s"] is None


def test_a_decaying_sway_settles_where_its_envelope_enters_the_band():
    period = sway_period(10.0)
    sway = 0.06 * np.exp(-T / 3.0) * np.cos(2 * math.pi * T / period)
    settle = phase_metrics(_run(sway, 10.0), 0.0, 30.0)["settling_time_s"]
    envelope_in = 3.0 * math.log(6.0)  # 0.06 exp(-t/3) = 0.01
    # the last peak above the band lies within half a period before the envelope crosses
    assert envelope_in - period / 2 <= settle <= envelope_in


def test_never_outside_is_zero_and_ending_outside_is_none():
    assert settling_time(T, np.full_like(T, 0.005), 0.01, hold_s=5.0) == 0.0
    rising = 0.02 * T / T[-1]
    assert settling_time(T, rising, 0.01, hold_s=0.0) is None


def test_back_inside_for_less_than_the_hold_is_not_settled():
    sway = np.where(T < 25.0, 0.02, 0.0)
    assert settling_time(T, sway, 0.01, hold_s=6.0) is None
    assert settling_time(T, sway, 0.01, hold_s=4.0) == pytest.approx(25.0)


def test_docstring_examples():
    failures, tried = doctest.testmod(metrics)
    assert tried > 0
    assert failures == 0


def _strict(text: str):
    def refuse(constant: str):
        raise ValueError(f"not JSON: {constant}")

    return json.loads(text, parse_constant=refuse)


def test_json_has_null_for_nan_and_plain_numbers_for_numpy():
    data = {
        "kept": math.nan,
        "inf": -math.inf,
        "n": np.int64(4),
        "x": np.float32(0.5),
        "ok": np.bool_(True),
        "rows": [(1.0, math.nan)],
        "path": Path("/tmp/x"),
    }
    assert _strict(to_json(data)) == {
        "kept": None,
        "inf": None,
        "n": 4,
        "x": 0.5,
        "ok": True,
        "rows": [[1.0, None]],
        "path": "/tmp/x",
    }


@pytest.mark.slow  # crane-offline paper-001 end to end
def test_offline_json_is_strict_json_with_the_kept_axes_as_null(tmp_path):
    from crane_bringup import offline

    out = tmp_path / "run.json"
    assert offline.main(["paper-001", "--no-compare", "--json", str(out)]) == 0
    text = out.read_text()
    data = _strict(text)
    assert "NaN" not in text
    assert None in data["paper-001"]["goals"][0]["goal"].values()


@pytest.mark.parametrize(
    "goal, words",
    [
        (
            {"t_sent": 0.5, "accepted": True, "status": "succeeded", "message": "arrived"},
            "  move at t=0.50 s: succeeded, arrived",
        ),
        ({"t_sent": 0.5, "accepted": True, "status": "canceled", "message": ""}, ": canceled"),
        ({"t_sent": 0.5, "accepted": True}, ": still running when the run ended (no result)"),
        ({"t_sent": 0.5, "accepted": False}, ": rejected by the trajectory node"),
        ({"t_sent": 0.5, "accepted": None}, ": never answered by the trajectory node"),
    ],
)
def test_every_move_outcome_is_said_in_words_without_a_dangling_comma(goal, words):
    line = metrics.format_goal(goal)
    assert line.endswith(words)
    assert not line.rstrip().endswith(",")


def test_step_timing_counts_unanswered_steps_but_not_the_last_one():
    t = np.arange(11) * 0.01
    answered = np.ones(11, dtype=bool)
    answered[[3, 4, 10]] = False  # the last step's answer may not be read before the end
    timing = metrics.step_timing(t, answered, late_steps=2, stepping_wall_s=0.2)
    assert (timing.steps, timing.missed_steps, timing.late_steps) == (11, 2, 2)
    assert timing.real_time_factor == pytest.approx(0.1 / 0.2)
    assert json.loads(to_json(timing.as_dict()))["real_time_factor"] == pytest.approx(0.5)


@pytest.mark.parametrize(
    "late, missed, sim_s, real_time, warns",
    [
        (0, 0, 10.0, True, None),
        (604, 0, 10.0, True, "604 steps late"),
        (0, 3, 10.0, True, "3 steps no drive force answered"),
        (0, 0, 9.0, True, "fell behind the wall clock (0.90x)"),
        (None, 0, 10.0, True, "counters never came"),
        (0, 0, 40.0, False, None),  # lockstep: faster than real time is the point
        (5, 0, 40.0, False, "5 steps timed out"),
    ],
)
def test_the_timing_line_warns_exactly_when_the_clock_was_not_kept(
    late, missed, sim_s, real_time, warns
):
    timing = metrics.StepTiming(1001, late, missed, sim_s, stepping_wall_s=10.0)
    text = metrics.format_timing(timing, real_time)
    assert text.startswith("  timing: 1001 steps, ")
    if warns is None:
        assert "WARNING" not in text
    else:
        assert "WARNING" in text and warns in text


def test_the_timing_line_gives_the_plants_loop_delay_when_it_reported_one():
    timing = metrics.StepTiming(1001, 0, 0, 10.0, 10.0, loop_delay_p99_ms=1.4249)
    text = metrics.format_timing(timing, real_time=True)
    assert text == (
        "  timing: 1001 steps, 0 late, 0 unanswered; 1.00x real time; loop delay p99 1.42 ms"
    )
    assert timing.as_dict()["loop_delay_p99_ms"] == pytest.approx(1.4249)
    silent = metrics.StepTiming(1001, 0, 0, 10.0, 10.0)
    assert "loop delay" not in metrics.format_timing(silent, real_time=True)


def test_residual_sway_is_the_max_over_the_last_two_seconds_of_either_plane():
    """A swing 1.5 s before the end is residual (the window is RESIDUAL_WINDOW_S = 2 s, not
    the last few samples), and a gantry-plane swing counts as much as a trolley-plane one."""
    zero = np.zeros_like(T)
    trolley = np.where(np.abs(T - 28.5) < 0.05, 0.05, 0.0)  # 1.5 s before the end
    gantry = np.where(np.abs(T - 10.0) < 0.05, 0.03, 0.0)  # mid-run, gantry plane only
    run = RunArrays(T, zero, zero, zero, np.full_like(T, 20.0), trolley, gantry, zero, zero)
    m = phase_metrics(run, 0.0, 30.0)
    assert metrics.RESIDUAL_WINDOW_S == pytest.approx(2.0)
    assert m["residual_sway_rad"] == pytest.approx(0.05)
    gantry_only = RunArrays(T, zero, zero, zero, np.full_like(T, 20.0), zero, gantry, zero, zero)
    g = phase_metrics(gantry_only, 0.0, 30.0)
    assert g["peak_sway_rad"] == pytest.approx(0.03)
    assert g["settling_time_s"] is not None and g["settling_time_s"] > 10.0
    late = phase_metrics(gantry_only, 0.0, 11.0)  # the phase ends 1 s after the swing
    assert late["residual_sway_rad"] == pytest.approx(0.03)


def test_falling_behind_warns_once_a_window_when_more_than_one_percent_came_late():
    from crane_bringup.metrics import FallingBehind

    watch = FallingBehind(200.0, window_s=5.0, late_fraction=0.01)
    assert watch.check(None, 0.0) is None  # no status yet
    assert watch.check({"steps": "100", "late_steps": "0"}, 0.0) is None  # the window opens
    # within the window: not yet judged, however late
    assert watch.check({"steps": "600", "late_steps": "300"}, 4.0) is None
    warning = watch.check({"steps": "2600", "late_steps": "500"}, 5.0)
    assert warning == (
        "500 of the last 2500 steps were late (20.0 %): this machine does not keep up with 200 Hz"
    )
    # the next window: 1 % exactly is still held, more is not
    assert watch.check({"steps": "3600", "late_steps": "510"}, 10.0) is None
    late = watch.check({"steps": "4600", "late_steps": "521"}, 15.0)
    assert late is not None and late.startswith("11 of the last 1000 steps")
    # a paused plant (no new steps) is not behind
    assert watch.check({"steps": "4600", "late_steps": "521"}, 20.0) is None
