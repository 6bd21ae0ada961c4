"""The shipped residual policies under conditions they were not trained on.

All three were trained on the figure-8 at Tc = 8 s without payload, on the default ``"paper"``
plant. Here they run at Tc = 6 s, with a 1 kg payload the nominal model does not know, on the
vertical circle, and on the ``"ideal"`` plant (no drivetrain effects), each against its base
controller (one cycle, seed 0; encoder noise hardly matters to these controllers, so another
seed alone would be no test). The assertions are the orderings measured, including those that
go against the residual: on the ideal plant the policies over FF no longer help. Running
under other conditions warns (:class:`PolicyConditionsWarning`).
"""

from __future__ import annotations

import re
import warnings
from functools import cache
from typing import Any

import pytest

from agents.experiments.runner import CycleMetrics, build_agent, policy_conditions, run_agent
from agents.residual import DEFAULT_POLICY, PolicyConditionsWarning
from tests.helpers import FIG8

CIRCLE = "crs_gym/A460Circle-v0"
HELD_OUT = {
    "Tc 6 s": (FIG8, {"Tc": 6.0}, r"Tc: trained 8\.0, now 6\.0"),
    "payload 1 kg": (FIG8, {"payload_kg": 1.0}, r"payload_kg: trained 0\.0, now 1\.0"),
    "circle": (CIRCLE, {}, r"env_id: trained 'crs_gym/A460Figure8-v0', now 'crs_gym/A460Circ"),
    "ideal plant": (FIG8, {"plant": "ideal"}, r"plant: trained 'paper', now 'ideal'"),
}
BASE = {"residual_ff": "ff", "residual_pd": "pd", "residual_ff_reference": "ff"}


@cache
def _run(
    agent: str, env_id: str, kwargs: tuple[tuple[str, Any], ...], clock: bool
) -> tuple[CycleMetrics, tuple[str, ...]]:
    """Cycle 0 of ``agent`` (a base name or a shipped policy) on ``env_id(**kwargs)``, seed 0,
    and the messages of the :class:`PolicyConditionsWarning` s it gave.

    :param clock: give the residual agent the conditions (its phase clock then follows Tc).
    """
    env_kwargs = dict(kwargs)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", PolicyConditionsWarning)
        if agent in BASE:
            conditions = policy_conditions(env_id, env_kwargs) if clock else None
            options = {"path": DEFAULT_POLICY.parent / agent, "conditions": conditions}
            made = build_agent("residual", env_id, env_kwargs, **options)
        else:
            made = build_agent(agent, env_id, env_kwargs)
        result = run_agent(made, env_id, 1, seed=0, env_kwargs=env_kwargs, progress=False)
    messages = tuple(str(w.message) for w in caught if w.category is PolicyConditionsWarning)
    return result.cycles[0], messages


def _held_out(agent: str, condition: str, clock: bool = True) -> CycleMetrics:
    """Cycle 0 under a held-out condition; a residual policy must have warned what differs."""
    env_id, kwargs, message = HELD_OUT[condition]
    metrics, messages = _run(agent, env_id, tuple(kwargs.items()), clock and agent in BASE)
    if agent in BASE:
        expected = message if clock else "the reference at step .* the one it was trained on"
        assert len(messages) == 1 and re.search(expected, messages[0]), messages
    else:
        assert messages == ()
    return metrics


@pytest.mark.parametrize("condition", ["Tc 6 s", "payload 1 kg", "circle"])
@pytest.mark.parametrize("policy", ["residual_ff", "residual_pd"])
def test_full_residual_stays_ahead_of_its_base(policy: str, condition: str) -> None:
    """Measured (avg joint deg, residual vs base): over FF 0.560 vs 1.325 (Tc 6 s), 0.615 vs
    1.349 (1 kg), 0.814 vs 1.105 (circle); over PD 0.674 vs 2.491, 0.602 vs 2.314, 0.446 vs
    1.441. Ahead, by about as much as on the training conditions (0.548 vs 1.315 over FF)
    except over FF on the circle."""
    residual, base = _held_out(policy, condition), _held_out(BASE[policy], condition)
    assert residual.rms_joint_deg_avg < 0.8 * base.rms_joint_deg_avg
    assert residual.rms_task_mm_avg < 0.8 * base.rms_task_mm_avg


@pytest.mark.parametrize("condition", ["Tc 6 s", "payload 1 kg", "circle"])
def test_reference_only_residual_beats_ff_on_the_paper_plant(condition: str) -> None:
    """Measured: 0.661 vs 1.325 deg at Tc 6 s, 0.710 vs 1.349 under 1 kg, 0.985 vs 1.105 deg
    on the circle: the feedforward correction it learned carries over on the plant it learned
    it on."""
    residual, ff = _held_out("residual_ff_reference", condition), _held_out("ff", condition)
    assert residual.rms_joint_deg_avg < ff.rms_joint_deg_avg
    assert residual.rms_task_mm_avg < ff.rms_task_mm_avg


def test_on_the_ideal_plant_the_policies_over_ff_no_longer_help() -> None:
    """Against the residual: on the ideal plant FF alone tracks at 0.343 deg / 2.91 mm, the
    full policy over FF at 0.354 / 3.11 and the reference-only one at 0.561 / 4.72. Both learned
    corrections for the paper plant's friction and dead zone, which the ideal plant lacks; the
    policy over PD still beats PD by far (0.258 vs 1.285 deg), since most of what it adds is
    the gravity compensation PD lacks on either plant."""
    ff = _held_out("ff", "ideal plant")
    reference_only = _held_out("residual_ff_reference", "ideal plant")
    full = _held_out("residual_ff", "ideal plant")
    assert reference_only.rms_joint_deg_avg > ff.rms_joint_deg_avg
    assert reference_only.rms_task_mm_avg > ff.rms_task_mm_avg
    assert full.rms_joint_deg_avg > 0.95 * ff.rms_joint_deg_avg  # no better than FF
    over_pd, pd = _held_out("residual_pd", "ideal plant"), _held_out("pd", "ideal plant")
    assert over_pd.rms_joint_deg_avg < 0.5 * pd.rms_joint_deg_avg


def test_at_another_period_the_clock_of_the_conditions_helps() -> None:
    """Without the conditions the policy's phase runs at the trained 8 s cycle: it warns when
    the observed reference departs from the trained one, and tracks worse (measured in cycle 0:
    0.682 instead of 0.661 deg for the reference-only policy, 0.576 instead of 0.560 over FF;
    the phase drifts further every cycle)."""
    for policy in ("residual_ff_reference", "residual_ff"):
        own_clock = _held_out(policy, "Tc 6 s", clock=False)
        assert _held_out(policy, "Tc 6 s").rms_joint_deg_avg < own_clock.rms_joint_deg_avg


def test_under_its_training_conditions_the_policy_runs_without_warning() -> None:
    """And it tracks as the README reports (0.548 deg, 3.33 mm over FF's 1.315 deg)."""
    residual, messages = _run("residual_ff", FIG8, (("Tc", 8.0),), False)
    conditioned, messages_too = _run("residual_ff", FIG8, (("Tc", 8.0), ("payload_kg", 0.0)), True)
    assert messages == messages_too == ()
    assert residual.rms_joint_deg_avg == pytest.approx(0.548, abs=0.01)
    assert residual.rms_task_mm_avg == pytest.approx(3.33, abs=0.05)
    assert conditioned == residual
