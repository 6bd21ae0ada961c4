"""The shipped residual policies under conditions they were not trained on.

All three were trained on the figure-8 at Tc = 8 s without payload, on the default ``"paper"``
plant. Here they run at Tc = 6 s, with a 1 kg payload the nominal model does not know, on the
vertical circle, and on the ``"ideal"`` plant (no drivetrain effects), each against its base
controller (one cycle, seed 0; encoder noise hardly matters to these controllers, so another
seed alone would be no test). The assertions are the orderings measured, including those that
go against the residual: on the ideal plant the reference-only policy makes FF worse. Running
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
    """Measured (avg joint deg from the encoders, residual vs base): over FF 0.590 vs 1.289
    (Tc 6 s), 0.631 vs 1.310 (1 kg), 0.835 vs 1.184 (circle); over PD 0.678 vs 2.339, 0.545 vs
    2.162, 0.481 vs 1.460. Ahead, by about as much as on the training conditions (0.590 vs
    1.277 over FF) except over FF on the circle (under a third of FF's error removed)."""
    residual, base = _held_out(policy, condition), _held_out(BASE[policy], condition)
    assert residual.rms_joint_deg_avg < 0.8 * base.rms_joint_deg_avg
    assert residual.rms_task_mm_avg < 0.8 * base.rms_task_mm_avg


@pytest.mark.parametrize("condition", ["Tc 6 s", "payload 1 kg", "circle"])
def test_reference_only_residual_beats_ff_on_the_paper_plant(condition: str) -> None:
    """Measured: 0.672 vs 1.289 deg at Tc 6 s, 0.715 vs 1.310 under 1 kg, 1.071 vs 1.184 deg
    on the circle: the feedforward correction it learned carries over on the plant it learned
    it on."""
    residual, ff = _held_out("residual_ff_reference", condition), _held_out("ff", condition)
    assert residual.rms_joint_deg_avg < ff.rms_joint_deg_avg
    assert residual.rms_task_mm_avg < ff.rms_task_mm_avg


def test_on_the_ideal_plant_the_reference_only_policy_hurts_the_full_one_no_longer_helps() -> None:
    """Against the residual: on the ideal plant FF alone tracks at 0.294 deg / 2.39 mm and the
    reference-only policy at 0.504 / 4.20: the feedforward it learned corrects the paper plant's
    friction and dead zone, which the ideal plant lacks. The full policy over FF, which also
    sees the tracking error, no longer helps there: 0.289 deg (2 % below FF, where it removes
    54 % on its own plant) and 2.74 mm (15 % above FF). The policy over PD beats PD by far
    (0.319 vs 1.170 deg), since most of what it adds is the gravity compensation PD lacks on
    either plant. (The policies trained on the earlier default preset helped FF there by 14 %.)"""
    ff = _held_out("ff", "ideal plant")
    reference_only = _held_out("residual_ff_reference", "ideal plant")
    full = _held_out("residual_ff", "ideal plant")
    assert reference_only.rms_joint_deg_avg > 1.3 * ff.rms_joint_deg_avg
    assert reference_only.rms_task_mm_avg > 1.3 * ff.rms_task_mm_avg
    assert abs(full.rms_joint_deg_avg - ff.rms_joint_deg_avg) < 0.1 * ff.rms_joint_deg_avg
    assert full.rms_task_mm_avg > ff.rms_task_mm_avg  # at home its error is 0.46 of FF's
    over_pd, pd = _held_out("residual_pd", "ideal plant"), _held_out("pd", "ideal plant")
    assert over_pd.rms_joint_deg_avg < 0.5 * pd.rms_joint_deg_avg


def test_at_another_period_the_clock_of_the_conditions_helps() -> None:
    """Without the conditions the policy's phase runs at the trained 8 s cycle: it warns when
    the observed reference departs from the trained one, and tracks worse (measured in cycle 0:
    0.704 instead of 0.672 deg for the reference-only policy, 0.601 instead of 0.590 over FF;
    the phase drifts further every cycle)."""
    for policy in ("residual_ff_reference", "residual_ff"):
        own_clock = _held_out(policy, "Tc 6 s", clock=False)
        assert _held_out(policy, "Tc 6 s").rms_joint_deg_avg < own_clock.rms_joint_deg_avg


def test_under_its_training_conditions_the_policy_runs_without_warning() -> None:
    """And it tracks as measured: 0.590 deg and 3.98 mm from the encoders over FF's 1.277 deg
    (0.633 deg and 4.23 mm of the true link state)."""
    residual, messages = _run("residual_ff", FIG8, (("Tc", 8.0),), False)
    conditioned, messages_too = _run("residual_ff", FIG8, (("Tc", 8.0), ("payload_kg", 0.0)), True)
    assert messages == messages_too == ()
    assert residual.rms_joint_deg_avg == pytest.approx(0.590, abs=0.01)
    assert residual.rms_task_mm_avg == pytest.approx(3.98, abs=0.05)
    assert residual.rms_joint_deg_link_avg == pytest.approx(0.633, abs=0.01)
    assert conditioned == residual
