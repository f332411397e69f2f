"""The one velocity reference type: its examples, the message edge, the drive's former name."""

from __future__ import annotations

import dataclasses
import doctest

from crane_common import reference
from crane_common.reference import Reference


def test_examples_in_the_docstrings_hold():
    result = doctest.testmod(reference)
    assert result.attempted > 0 and result.failed == 0


def test_message_round_trip_keeps_every_field_and_the_stamp():
    from builtin_interfaces.msg import Time

    ref = Reference(12.25, 1.5, -0.25, 0.5, 0.125, -0.75, active=True)
    msg = ref.to_msg("shaper", Time(sec=12, nanosec=250_000_000), "world")
    assert (msg.source, msg.active, msg.header.frame_id) == ("shaper", True, "world")
    assert Reference.from_msg(msg) == ref


def test_unsaid_active_goes_out_as_false():
    assert Reference(0.0).to_msg("trajectory").active is False


def test_replace_keeps_active_and_changes_it_when_asked():
    ref = Reference(1.0, active=True)
    assert dataclasses.replace(ref, stamp_s=2.0).active is True
    assert dataclasses.replace(ref, active=False).active is False
