"""``benchmark_agents``' figures against an agent whose cost is known: a PD that burns 2 ms of
its thread's CPU time on every tenth step, beside the plain PD."""

from __future__ import annotations

import time

import numpy as np

from agents.experiments.benchmark import benchmark_agents
from agents.pd import PDAgent

#: CPU time (s) the bursty agent spends on each tenth step.
BURST_S = 0.002


class BurstyPD(PDAgent):
    """The PD law, with :data:`BURST_S` of busy CPU time on every tenth ``act``."""

    name = "bursty-pd"
    calls = 0

    def act(self, obs: np.ndarray) -> np.ndarray:
        self.calls += 1
        if self.calls % 10 == 0:
            end = time.thread_time() + BURST_S
            while time.thread_time() < end:
                pass
        return super().act(obs)


def test_the_p99_is_a_burst_step_and_the_median_the_chunks_mean() -> None:
    bursty, plain = benchmark_agents(
        [("bursty", "tests.test_benchmark_agents:BurstyPD", {}), ("pd", "pd", {})], chunk=500
    )
    assert bursty.label == "bursty" and plain.label == "pd"
    assert bursty.steps == plain.steps and bursty.chunks == plain.chunks == -(-bursty.steps // 500)
    # one step in ten is a burst: the 99th percentile of single steps is at least the burst
    assert bursty.agent_p99_us >= 1e6 * BURST_S
    # a chunk's mean carries a tenth of the burst per step, so its median does too
    assert 1e5 * BURST_S <= bursty.agent_median_us < bursty.agent_p99_us
    assert plain.agent_p99_us < 0.5e6 * BURST_S and plain.agent_median_us < bursty.agent_median_us
    # the env step is the same work for both: the chunk less the agent's calls
    assert plain.env_median_us > 0 and bursty.total_median_us > plain.total_median_us


def test_the_env_kwargs_reach_the_env() -> None:
    # Tc 2 s: a 1 s lead-in and one 2 s cycle are 3,000 steps, 200 of them the warm-up
    (timing,) = benchmark_agents([("pd", "pd", {})], env_kwargs={"Tc": 2.0, "plant": "ideal"})
    assert timing.steps == 2800 and timing.chunks == 6
