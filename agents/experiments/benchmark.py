"""Time per 1 ms control step of each agent (act + observe) beside the env step it drives.

The target is a real-time 1 kHz loop on one core, as on the paper's arm (Sec. 5.1): env step +
act + observe < 1 ms.
Each agent runs its own episode on the figure-8 (learning included, so LWPR-FF's cost is the
one at the RF count it reaches there); the env's step is timed in the same loop, so the
machine's load hits both alike.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from agents.experiments.runner import DEFAULT_ENV_ID, build_agent, make_env

#: (label, agent name, options) of the default benchmark.
CASES: list[tuple[str, str, dict[str, Any]]] = [
    ("pd", "pd", {}),
    ("ff", "ff", {}),
    ("ct", "ct", {}),
    ("lwpr-ff rbd k=10", "lwpr-ff", {"init": "rbd", "update_every": 10}),
    ("lwpr-ff rbd k=1", "lwpr-ff", {"init": "rbd", "update_every": 1}),
]
_WARMUP = 200  # steps not timed (first calls, caches)


@dataclass
class StepTiming:
    """Per-step times (microseconds) of one agent's episode.

    :param label: case name.
    :param agent_mean_us: mean of act + observe.
    :param agent_p99_us: 99th percentile of act + observe.
    :param env_mean_us: mean of the env step alone.
    :param total_mean_us: mean of env + act + observe.
    :param total_p99_us: 99th percentile of env + act + observe.
    :param total_max_us: slowest step.
    :param steps: timed steps.
    :param num_rfs: receptive fields per output at the end, or None.
    """

    label: str
    agent_mean_us: float
    agent_p99_us: float
    env_mean_us: float
    total_mean_us: float
    total_p99_us: float
    total_max_us: float
    steps: int
    num_rfs: list[int] | None

    def to_dict(self) -> dict[str, Any]:
        """Plain data."""
        return asdict(self)


def time_agent(
    label: str,
    name: str,
    options: dict[str, Any],
    env_id: str = DEFAULT_ENV_ID,
    n_cycles: int = 1,
    seed: int = 0,
) -> StepTiming:
    """Time every step of one episode of ``n_cycles`` cycles (after a short warm-up).

    :param label: case name for the table.
    :param name: registered agent name.
    :param options: the agent's options.
    :param env_id: env to run on.
    :param n_cycles: trajectory cycles (the lead-in is run and timed too).
    :param seed: env seed.
    """
    agent = build_agent(name, env_id, None, **options)
    env = make_env(env_id, n_cycles)
    clock = time.perf_counter
    agent_s, env_s = [], []
    try:
        obs, _ = env.reset(seed=seed)
        agent.reset(obs)
        done = False
        while not done:
            t0 = clock()
            action = agent.act(obs)
            t1 = clock()
            next_obs, reward, terminated, truncated, _ = env.step(action)
            t2 = clock()
            agent.observe(obs, action, float(reward), next_obs)
            t3 = clock()
            agent_s.append(t1 - t0 + t3 - t2)
            env_s.append(t2 - t1)
            obs, done = next_obs, terminated or truncated
    finally:
        env.close()
    a = 1e6 * np.asarray(agent_s[_WARMUP:])
    e = 1e6 * np.asarray(env_s[_WARMUP:])
    total = a + e
    rfs = getattr(agent, "num_rfs", None)
    return StepTiming(
        label=label,
        agent_mean_us=float(a.mean()),
        agent_p99_us=float(np.percentile(a, 99)),
        env_mean_us=float(e.mean()),
        total_mean_us=float(total.mean()),
        total_p99_us=float(np.percentile(total, 99)),
        total_max_us=float(total.max()),
        steps=len(total),
        num_rfs=None if rfs is None else [int(k) for k in rfs],
    )


def benchmark_agents(
    cases: list[tuple[str, str, dict[str, Any]]] | None = None,
    env_id: str = DEFAULT_ENV_ID,
    n_cycles: int = 1,
) -> list[StepTiming]:
    """:func:`time_agent` of every case.

    :param cases: ``(label, agent name, options)`` triples (``None``: :data:`CASES`).
    :param env_id: env to run on.
    :param n_cycles: trajectory cycles per case.
    """
    return [time_agent(*case, env_id=env_id, n_cycles=n_cycles) for case in (cases or CASES)]
