"""CPU time per 1 ms control step of each agent (act + observe) beside the env step it drives.

The target is a real-time 1 kHz loop on one core, as on the paper's arm (Sec. 5.1): env step +
act + observe < 1 ms. Each agent runs its own episode on the figure-8 (learning included, so
LWPR-FF's cost is the one at the RF count it reaches there; I-SSGPR-FF's is constant per
update, :mod:`agents.issgpr`). All the agents' episodes run side
by side, in turn one chunk of steps each, round after round, so a burst of load on a shared
machine falls on all of them alike. A chunk is timed by this process's CPU time
(:func:`time.process_time`), which waiting for a core does not count; the agent's share is the
CPU time of its calls (:func:`time.thread_time` around ``act`` and ``observe``, each reading
costing well under a microsecond). The figures are the median over the chunks and the largest
chunk mean, and the 99th percentile of the agent's CPU time per step (``agent_p99_us``): with
updates at 100 Hz one step in ten carries an update, so the p99 is an update step's cost. A
thread's CPU time, unlike the wall clock, does not count the time the thread waits for a core,
so that percentile says little about the machine's other tenants; single-step percentiles of
the wall clock would, and are not reported.
"""

from __future__ import annotations

import time
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

from agents.experiments.env_ids import DEFAULT_ENV_ID
from agents.experiments.runner import build_agent, make_env

#: (label, agent name, options) of the default benchmark.
CASES: list[tuple[str, str, dict[str, Any]]] = [
    ("pd", "pd", {}),
    ("ff", "ff", {}),
    ("ct", "ct", {}),
    ("lwpr-ff rbd k=10", "lwpr-ff", {"init": "rbd", "update_every": 10}),
    ("lwpr-ff rbd k=1", "lwpr-ff", {"init": "rbd", "update_every": 1}),
    ("issgpr-ff rbd k=10", "issgpr-ff", {"init": "rbd"}),  # its defaults: D = 200, 100 Hz
]
#: Steps per timed chunk.
CHUNK = 500
_WARMUP = 200  # steps run before the first chunk (first calls, caches)


@dataclass
class StepTiming:
    """CPU time per step (microseconds) of one agent's episode, over its chunks.

    :param label: case name.
    :param agent_median_us: median over the chunks of act + observe per step.
    :param agent_p99_us: 99th percentile over the timed steps of act + observe (CPU time).
    :param env_median_us: median of the env step per step (the chunk less the agent's calls).
    :param total_median_us: median of env + act + observe per step.
    :param total_q1_us: first quartile of the same.
    :param total_q3_us: third quartile of the same.
    :param total_max_chunk_us: the slowest chunk's mean per step.
    :param steps: timed steps.
    :param chunks: timed chunks.
    :param num_rfs: receptive fields per output at the end, or None.
    """

    label: str
    agent_median_us: float
    agent_p99_us: float
    env_median_us: float
    total_median_us: float
    total_q1_us: float
    total_q3_us: float
    total_max_chunk_us: float
    steps: int
    chunks: int
    num_rfs: list[int] | None = field(default=None)

    def to_dict(self) -> dict[str, Any]:
        """Plain data."""
        return asdict(self)


class _Episode:
    """One agent's episode, advanced a chunk at a time."""

    def __init__(
        self,
        name: str,
        options: dict[str, Any],
        env_id: str,
        n_cycles: int,
        env_kwargs: dict[str, Any] | None = None,
    ) -> None:
        self.agent = build_agent(name, env_id, env_kwargs, **options)
        self.env = make_env(env_id, n_cycles, env_kwargs)
        self.obs, _ = self.env.reset(seed=0)
        self.agent.reset(self.obs)
        self.done = False
        self.chunks: list[tuple[float, float, int]] = []  # (total s, agent s, steps)
        self.agent_steps: list[float] = []  # agent s of each timed step
        self._advance(_WARMUP)
        self.agent_steps.clear()

    def _advance(self, steps: int) -> tuple[float, int]:
        """Up to ``steps`` steps; the agent's CPU seconds and the steps taken."""
        agent, step, clock = self.agent, self.env.step, time.thread_time
        record = self.agent_steps.append
        obs, agent_s, n = self.obs, 0.0, 0
        while n < steps and not self.done:
            t0 = clock()
            action = agent.act(obs)
            t1 = clock()
            next_obs, reward, terminated, truncated, _ = step(action)
            t2 = clock()
            agent.observe(obs, action, float(reward), next_obs)
            this = t1 - t0 + clock() - t2
            record(this)
            agent_s += this
            obs, self.done, n = next_obs, terminated or truncated, n + 1
        self.obs = obs
        return agent_s, n

    def chunk(self, steps: int) -> None:
        """Time one chunk of ``steps`` steps (fewer at the episode's end)."""
        cpu = time.process_time()
        agent_s, n = self._advance(steps)
        total = time.process_time() - cpu
        if n:
            self.chunks.append((total, agent_s, n))

    def timing(self, label: str) -> StepTiming:
        """The summary of the chunks timed so far."""
        if not self.chunks:
            raise ValueError(f"case {label!r}: no chunk was timed (the episode ended in warm-up)")
        c = np.array(self.chunks)
        per_step = 1e6 * c[:, :2] / c[:, 2:3]
        total, agent = per_step[:, 0], per_step[:, 1]
        q1, median, q3 = np.percentile(total, [25, 50, 75])
        rfs = getattr(self.agent, "num_rfs", None)
        return StepTiming(
            label=label,
            agent_median_us=float(np.median(agent)),
            agent_p99_us=float(1e6 * np.percentile(self.agent_steps, 99)),
            env_median_us=float(np.median(total - agent)),
            total_median_us=float(median),
            total_q1_us=float(q1),
            total_q3_us=float(q3),
            total_max_chunk_us=float(total.max()),
            steps=int(c[:, 2].sum()),
            chunks=len(c),
            num_rfs=None if rfs is None else [int(k) for k in rfs],
        )

    def close(self) -> None:
        self.env.close()


def benchmark_agents(
    cases: list[tuple[str, str, dict[str, Any]]] | None = None,
    env_id: str = DEFAULT_ENV_ID,
    n_cycles: int = 1,
    chunk: int = CHUNK,
    env_kwargs: dict[str, Any] | None = None,
) -> list[StepTiming]:
    """Every case's episode of ``n_cycles`` cycles, the cases in turn a chunk at a time.

    :param cases: ``(label, agent name, options)`` triples (``None``: :data:`CASES`).
    :param env_id: env to run on.
    :param n_cycles: trajectory cycles per case (the lead-in is run and timed too).
    :param chunk: steps per timed chunk.
    :param env_kwargs: the env's further ``gym.make`` arguments (its plant, Tc, ...).
    :raises ValueError: for a chunk below 1.
    """
    if chunk < 1:
        raise ValueError(f"chunk={chunk!r} must be >= 1")
    cases = cases or CASES
    episodes: list[_Episode] = []
    try:
        for _, name, options in cases:
            episodes.append(_Episode(name, options, env_id, n_cycles, env_kwargs))
        while not all(e.done for e in episodes):
            for e in episodes:
                if not e.done:
                    e.chunk(chunk)
        return [e.timing(label) for e, (label, _, _) in zip(episodes, cases, strict=True)]
    finally:
        for e in episodes:
            e.close()
