"""Beyond the paper: LWPR-FF against I-SSGPR-FF in closed loop, on the same runs' conditions.

The reproduction's LWPR-FF runs (``lwpr-<init>``, ``lwpr-rbd-payload``) get twins that differ
only in the learner, ``issgpr-<init>`` and ``issgpr-rbd-payload``
(:class:`agents.issgpr_ff.ISSGPRFFAgent`, I-SSGPR of Gijsberts & Metta 2013): the same env,
seeds, gains, babbling data sets, cycles and payload schedule, and every control line shared
(:class:`agents.learned_ff.LearnedFFAgent`). A transfer test adds, for each learner, a run
that learns the figure-8 from the RBD initialisation for the learning runs' cycles, then
freezes its model and tracks the circle (:data:`TRANSFER_ENV_ID`) for the fixed controllers'
cycles, with FF on the circle beside them (``ff-circle``). The comparison is scored from the
encoders, like the paper's tables.

**Criteria**, fixed here before any run (:data:`CRITERIA`): for each initialisation the lower
seed-mean average task error (mm) wins, in the first cycle (what the initialisation gives)
and in the last (what learning reaches); on the payload run the lower error in the payload's
first cycle (the jump) and in the last cycle (the recovery); on the transfer the lower
error over the frozen run's cycles; and the lower compute per control step (:data:`COMPUTE`).
The margin is the loser's figure over the winner's.

The compute row is not read from the learning runs, which share the machine with each other:
after them, :func:`compute_p99` runs both learners' RBD agents for one figure-8 cycle side by
side in one process, a chunk of steps each in turn
(:func:`agents.experiments.benchmark.benchmark_agents`), and takes each one's 99th percentile
of the CPU time of ``act`` + ``observe`` over single steps. With updates at 100 Hz one step in
ten updates the model, so the p99 is an update step's cost; LWPR's grows with its receptive
fields, which one cycle from RBD leaves at the count it reaches there.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from agents.experiments.paper.claims import INIT_NAMES, INITS
from agents.experiments.paper.records import Series
from agents.experiments.paper.tables import Table, pm
from agents.experiments.runspec import RunSpec

if TYPE_CHECKING:  # runs imports this module
    from agents.experiments.paper.runs import Settings

#: The learners compared: run-label prefix -> (registered agent, name in tables).
LEARNERS = {"lwpr": ("lwpr-ff", "LWPR-FF"), "issgpr": ("issgpr-ff", "I-SSGPR-FF")}
#: The label prefix of the runs this section adds (the LWPR-FF runs are the reproduction's).
ADDED = "issgpr"
#: The task of the transfer test (the models learn on the experiment's own task).
TRANSFER_ENV_ID = "crs_gym/A460Circle-v0"


@dataclass(frozen=True)
class Criterion:
    """One comparison: which run, which cycle, lower average task error (mm) wins.

    :param name: the row's name.
    :param run: the run label without its learner prefix (``rbd``, ``rbd-payload``, ...).
    :param cycle: ``"first"``, ``"last"``, ``"payload"`` (the payload's first cycle) or
        ``"all"`` (the mean over the run's cycles).
    """

    name: str
    run: str
    cycle: str


CRITERIA: tuple[Criterion, ...] = (
    *(Criterion(f"{INIT_NAMES[i]}: first cycle", i, "first") for i in INITS),
    *(Criterion(f"{INIT_NAMES[i]}: last cycle", i, "last") for i in INITS),
    Criterion("payload (RBD): its first cycle", "rbd-payload", "payload"),
    Criterion("payload (RBD): last cycle", "rbd-payload", "last"),
    Criterion("transfer to the circle (RBD, frozen)", "rbd-circle", "all"),
)


#: The compute row's name: CPU time of act + observe per 1 ms step, its 99th percentile.
COMPUTE = "compute per control step, p99 (µs, RBD, one cycle)"


def compute_p99(settings: Settings) -> dict[str, float]:
    """Each learner's p99 CPU time (µs) of ``act`` + ``observe`` per control step, keyed by its
    table name: RBD initialisation, the experiment's gains (and LWPR-FF's options), one cycle
    of the experiment's env (its id and kwargs, the plant included), both timed side by side
    (module docstring)."""
    from agents.experiments.benchmark import benchmark_agents  # the runs do not need it

    gains = dict(settings.gains or {})
    cases = [
        (name, agent, {"init": "rbd", **gains} | (settings.lwpr_ff if prefix == "lwpr" else {}))
        for prefix, (agent, name) in LEARNERS.items()
    ]
    timings = benchmark_agents(cases, settings.env_id, 1, env_kwargs=settings.run_env_kwargs)
    return {r.label: r.agent_p99_us for r in timings}


def plan_learners(settings: Settings, seed: int, lwpr_runs: Sequence[RunSpec]) -> list[RunSpec]:
    """The I-SSGPR-FF twins of one seed's LWPR-FF runs and the transfer runs of both
    learners and FF (module docstring).

    A twin is its LWPR-FF run with another label and agent and the options without
    ``settings.lwpr_ff`` (which are LWPR's own; the twin takes I-SSGPR-FF's defaults). It
    keeps no trace (the figures trace the LWPR-FF runs only).

    :param settings: the experiment.
    :param seed: the seed.
    :param lwpr_runs: the seed's LWPR-FF runs, labelled ``lwpr-...``, in the plan's order.
    :raises ValueError: for a run that is not one of the seed's LWPR-FF runs.
    """
    agent = LEARNERS[ADDED][0]
    specs = []
    for spec in lwpr_runs:
        if spec.agent != LEARNERS["lwpr"][0] or not spec.label.startswith("lwpr-"):
            raise ValueError(f"run {spec.name!r} ({spec.agent}) is not an LWPR-FF run")
        if spec.seed != seed:
            raise ValueError(f"run {spec.name!r} has seed {spec.seed}, expected {seed}")
        options = {k: v for k, v in spec.options.items() if k not in settings.lwpr_ff}
        label = ADDED + spec.label.removeprefix("lwpr")
        specs.append(replace(spec, label=label, agent=agent, options=options, trace_cycles=()))
    env_kwargs = settings.run_env_kwargs
    gains = dict(settings.gains or {})
    for prefix, (name, _) in LEARNERS.items():
        options = {"init": "rbd", **gains} | (settings.lwpr_ff if prefix == "lwpr" else {})
        specs.append(
            RunSpec(
                f"{prefix}-rbd-circle",
                name,
                options,
                env_id=TRANSFER_ENV_ID,
                env_kwargs=env_kwargs,
                seed=seed,
                cycles=settings.fixed_cycles,
                pretrain_env_id=settings.env_id,
                pretrain_cycles=settings.cycles,
            )
        )
    specs.append(
        RunSpec(
            "ff-circle",
            "ff",
            dict(gains),
            env_id=TRANSFER_ENV_ID,
            env_kwargs=env_kwargs,
            seed=seed,
            cycles=settings.fixed_cycles,
        )
    )
    return specs


def _errors(series: Series, cycle: str, payload_cycle: int) -> NDArray[np.float64]:
    """``(S,)`` average task error (mm) of each seed at ``cycle`` (:class:`Criterion`)."""
    if cycle == "all":
        mean: NDArray[np.float64] = series.task_avg.mean(axis=1)
        return mean
    return series.task_avg[:, {"first": 0, "last": -1, "payload": payload_cycle}[cycle]]


def learners_table(series: dict[str, Series]) -> Table:
    """Table 2's layout for both learners: task RMS (mm) in the first and the last cycle."""
    rows = []
    for init in INITS:
        for prefix, (_, name) in LEARNERS.items():
            s = series[f"{prefix}-{init}"]
            for when, c in (("Initial", 0), ("Final", -1)):
                task = s.task[:, c, :]
                cells = [pm(task[:, a]) for a in range(3)] + [pm(task.mean(axis=1))]
                rows.append([f"{name} {INIT_NAMES[init]} {when}", *cells])
    transfer = [(f"{p}-rbd-circle", f"{name} RBD, frozen, circle") for p, (_, name) in
                LEARNERS.items()] + [("ff-circle", "FF (fixed), circle")]  # fmt: skip
    for label, row in transfer:
        task = series[label].task.mean(axis=1)  # (S, 3): over the cycles
        rows.append([row, *(pm(task[:, a]) for a in range(3)), pm(task.mean(axis=1))])
    return Table(["RMS error (mm)", "x", "y", "z", "avg"], rows)


def _verdict(criterion: str, figures: Mapping[str, float]) -> dict[str, Any]:
    """Lower wins; the margin is the other's figure over the winner's."""
    winner = min(figures, key=figures.__getitem__)
    loser = max(figures, key=figures.__getitem__)
    return {"criterion": criterion, **figures, "winner": winner,
            "margin": figures[loser] / figures[winner]}  # fmt: skip


def verdicts(
    series: dict[str, Series], payload_cycle: int, compute: Mapping[str, float] | None = None
) -> list[dict[str, Any]]:
    """Each criterion of :data:`CRITERIA` (both learners' seed-mean error), then with
    ``compute`` (:func:`compute_p99`) the :data:`COMPUTE` row: the winner and the margin.

    :raises ValueError: for a ``compute`` without exactly the two learners' figures.
    """
    out = []
    for c in CRITERIA:
        errors = {
            name: float(_errors(series[f"{prefix}-{c.run}"], c.cycle, payload_cycle).mean())
            for prefix, (_, name) in LEARNERS.items()
        }
        out.append(_verdict(c.name, errors))
    if compute is not None:
        names = [name for _, name in LEARNERS.values()]
        if sorted(compute) != sorted(names):
            raise ValueError(f"compute={dict(compute)!r} must give the p99 of each of {names}")
        out.append(_verdict(COMPUTE, {name: float(compute[name]) for name in names}))
    return out


def verdicts_table(
    series: dict[str, Series], payload_cycle: int, compute: Mapping[str, float] | None = None
) -> Table:
    """:func:`verdicts` as a table, the per-seed spread beside each mean error."""
    rows = []
    names = [name for _, name in LEARNERS.values()]
    for i, v in enumerate(verdicts(series, payload_cycle, compute)):
        if i < len(CRITERIA):
            c = CRITERIA[i]
            cells = [pm(_errors(series[f"{p}-{c.run}"], c.cycle, payload_cycle))
                     for p in LEARNERS]  # fmt: skip
        else:
            cells = [f"{v[name]:.0f}" for name in names]
        rows.append([v["criterion"], *cells, v["winner"], f"{v['margin']:.2f}x"])
    return Table(["avg task error (mm); compute (µs)", *names, "lower", "margin"], rows)
