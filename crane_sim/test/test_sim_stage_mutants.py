"""A gap the mutation run (tools/mutation.py) found in crane_sim.stage: every re-send of
a step left unanswered is counted (test_stage checks one)."""

from __future__ import annotations

from crane_common.crane import CraneDescription
from crane_common.lockstep import RESEND_AFTER_S
from crane_sim.model import CraneParams, CranePlant
from crane_sim.stage import PlantConfig, PlantStage


def test_every_resend_of_an_unanswered_step_is_counted() -> None:
    stage = PlantStage(CranePlant(CraneParams()), CraneDescription(), PlantConfig())
    stage.start(10.0)
    for k in (1, 2, 3):
        assert stage.watch(10.0 + k * RESEND_AFTER_S, 0.05).resend is True
        assert stage.counters.resent_steps == k
    assert stage.counters.steps == 0  # still the first step, unanswered
