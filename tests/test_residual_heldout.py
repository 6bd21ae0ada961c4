"""The shipped residual policies under conditions they were not trained on.

All three were trained on the figure-8 at Tc = 8 s without payload. Here they run at Tc = 6 s,
with a 1 kg payload the nominal model does not know, and on the vertical circle, each against
its base controller (one cycle, seed 0; encoder noise hardly matters to these controllers, so
another seed alone would be no test). The assertions are the orderings measured, including the
one that goes against the residual: the reference-only policy loses to plain FF under the
payload. Running under other conditions warns (:class:`PolicyConditionsWarning`).
"""

from __future__ import annotations

import re
import warnings
from functools import cache
from typing import Any

import pytest

from agents.experiments.runner import CycleMetrics, build_agent, run_agent
from agents.residual import DEFAULT_POLICY, PolicyConditionsWarning
from tests.helpers import FIG8

CIRCLE = "crs_gym/A460Circle-v0"
HELD_OUT = {
    "Tc 6 s": (FIG8, {"Tc": 6.0}, r"Tc: trained 8\.0, now 6\.0"),
    "payload 1 kg": (FIG8, {"payload_kg": 1.0}, r"payload_kg: trained 0\.0, now 1\.0"),
    "circle": (CIRCLE, {}, r"env_id: trained 'crs_gym/A460Figure8-v0', now 'crs_gym/A460Circ"),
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
            conditions = {**env_kwargs, "env_id": env_id} if clock else None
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


@pytest.mark.parametrize("condition", list(HELD_OUT))
@pytest.mark.parametrize("policy", ["residual_ff", "residual_pd"])
def test_full_residual_stays_ahead_of_its_base(policy: str, condition: str) -> None:
    """Measured (avg joint deg, residual vs base): over FF 0.027 vs 0.383 (Tc 6 s), 0.035 vs
    0.289 (1 kg), 0.045 vs 0.297 (circle); over PD 0.226 vs 1.569, 0.188 vs 1.440, 0.142 vs
    0.712. Ahead, but by less than on the training conditions (0.018 vs 0.362 over FF)."""
    residual, base = _held_out(policy, condition), _held_out(BASE[policy], condition)
    assert residual.rms_joint_deg_avg < 0.5 * base.rms_joint_deg_avg
    assert residual.rms_task_mm_avg < 0.5 * base.rms_task_mm_avg


@pytest.mark.parametrize("condition", ["Tc 6 s", "circle"])
def test_reference_only_residual_beats_ff_on_another_timing_or_path(condition: str) -> None:
    """Measured: 0.261 vs 0.383 deg at Tc 6 s, 0.235 vs 0.297 deg on the circle."""
    residual, ff = _held_out("residual_ff_reference", condition), _held_out("ff", condition)
    assert residual.rms_joint_deg_avg < ff.rms_joint_deg_avg
    assert residual.rms_task_mm_avg < ff.rms_task_mm_avg


def test_reference_only_residual_loses_to_ff_under_a_payload() -> None:
    """Against the residual: with 1 kg at the tool, FF alone tracks better (0.289 vs 0.343 deg,
    1.66 vs 3.47 mm). The payload brings the true arm closer to FF's too-heavy nominal forearm,
    while the reference-only policy keeps adding the feedforward correction it learned for the
    unloaded arm, and it has no feedback to notice."""
    residual = _held_out("residual_ff_reference", "payload 1 kg")
    ff = _held_out("ff", "payload 1 kg")
    assert residual.rms_joint_deg_avg > ff.rms_joint_deg_avg
    assert residual.rms_task_mm_avg > ff.rms_task_mm_avg


def test_at_another_period_the_clock_of_the_conditions_helps() -> None:
    """Without the conditions the policy's phase runs at the trained 8 s cycle: it warns when
    the observed reference departs from the trained one, and tracks worse (measured in cycle 0:
    0.284 instead of 0.261 deg for the reference-only policy, 0.034 instead of 0.027 over FF;
    the phase drifts further every cycle: in cycle 1, 0.43 and 0.062 deg)."""
    for policy in ("residual_ff_reference", "residual_ff"):
        own_clock = _held_out(policy, "Tc 6 s", clock=False)
        assert _held_out(policy, "Tc 6 s").rms_joint_deg_avg < own_clock.rms_joint_deg_avg


def test_under_its_training_conditions_the_policy_runs_without_warning() -> None:
    """And it tracks as the README reports (0.018 deg, 0.15 mm over FF's 0.362 deg)."""
    residual, messages = _run("residual_ff", FIG8, (("Tc", 8.0),), False)
    conditioned, messages_too = _run("residual_ff", FIG8, (("Tc", 8.0), ("payload_kg", 0.0)), True)
    assert messages == messages_too == ()
    assert residual.rms_joint_deg_avg == pytest.approx(0.018, abs=0.002)
    assert residual.rms_task_mm_avg == pytest.approx(0.15, abs=0.02)
    assert conditioned == residual
