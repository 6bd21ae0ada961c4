"""The paper's Sec. 5.3 statements, each checked on the measured numbers (seed means).

Every check compares measured values only; the paper's numbers appear as the statement's
evidence column. Thresholds that turn a qualitative statement into a test are named here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from agents.experiments.paper import paper_numbers as paper
from agents.experiments.paper.records import Series

INITS = ("mb", "rbd", "gravity")
INIT_NAMES = {"mb": "MB", "rbd": "RBD", "gravity": "Grav"}
#: "All converge": the last cycles' average errors lie within this fraction of their mean.
CONVERGENCE_SPREAD = 0.25
#: "Much smaller z error than PD": LWPR-FF's first-cycle z error below this share of PD's.
MUCH_SMALLER = 0.5
#: "Re-adapts": the last cycle has recovered more than this share of the payload's jump.
READAPT_SHARE = 0.5
#: "Changes for good": FF's last cycle differs from its unloaded one by more than this share.
LASTING_CHANGE = 0.1


@dataclass
class Claim:
    """One statement, checked.

    :param claim: the statement.
    :param paper: the paper's evidence for it (table, figure or section).
    :param measured: this run's numbers.
    :param holds: whether the numbers support it.
    """

    claim: str
    paper: str
    measured: str
    holds: bool


def _first_last(s: Series) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    return s.joint_avg[:, 0], s.joint_avg[:, -1]


def _fixed_and_init_claims(series: dict[str, Series]) -> list[Claim]:
    ff, ct, pd = (series[k].joint_avg.mean() for k in ("ff", "ct", "pd"))
    first = {i: _first_last(series[f"lwpr-{i}"])[0].mean() for i in INITS}
    last = {i: _first_last(series[f"lwpr-{i}"])[1].mean() for i in INITS}
    finals = [paper.TABLE2[(i, "last")][3] for i in INITS]
    spread = (max(last.values()) - min(last.values())) / np.mean(list(last.values()))
    by_init = ", ".join
    return [
        Claim(
            "FF beats CT (avg joint RMS)",
            f"{paper.TABLE1['ff'][3]} < {paper.TABLE1['ct'][3]} deg (Table 1)",
            f"{ff:.3f} vs {ct:.3f} deg",
            ff < ct,
        ),
        Claim(
            "MB is best in the first cycle",
            "MB < RBD, Grav (Fig. 2)",
            by_init(f"{INIT_NAMES[i]} {first[i]:.3f}" for i in INITS) + " deg",
            first["mb"] < min(first["rbd"], first["gravity"]),
        ),
        Claim(
            "RBD beats gravity-only in the first cycle",
            "RBD < Grav (Fig. 2)",
            f"{first['rbd']:.3f} vs {first['gravity']:.3f} deg",
            first["rbd"] < first["gravity"],
        ),
        Claim(
            f"all initialisations converge (last cycles within {CONVERGENCE_SPREAD:.0%})",
            f"{min(finals)}-{max(finals)} mm ({paper.table2_final_spread():.0%}, Table 2)",
            by_init(f"{INIT_NAMES[i]} {last[i]:.3f}" for i in INITS) + f" deg; spread {spread:.0%}",
            spread < CONVERGENCE_SPREAD,
        ),
        Claim(
            "every LWPR-FF ends below FF",
            "Fig. 2",
            f"max last {max(last.values()):.3f} vs FF {ff:.3f} deg",
            max(last.values()) < ff,
        ),
        Claim(
            "FF beats LWPR-FF (RBD) in the first cycle",
            "Sec. 5.3",
            f"{ff:.3f} vs {first['rbd']:.3f} deg",
            ff < first["rbd"],
        ),
        Claim(
            "FF beats LWPR-FF (MB) in the first cycle",
            "Sec. 5.3",
            f"{ff:.3f} vs {first['mb']:.3f} deg",
            ff < first["mb"],
        ),
        Claim(
            "PD is the worst controller",
            "Sec. 5.3, Fig. 3",
            f"PD {pd:.3f} deg vs FF {ff:.3f}, CT {ct:.3f}",
            pd > max(ff, ct),
        ),
    ]


def _task_space_claims(series: dict[str, Series]) -> list[Claim]:
    y_largest = []
    for init in INITS:
        task = series[f"lwpr-{init}"].task.mean(axis=0)  # (C, 3)
        y_largest += [bool(np.argmax(task[0]) == 1), bool(np.argmax(task[-1]) == 1)]
    pd_task = series["pd"].task.mean(axis=(0, 1))
    rbd_z = series["lwpr-rbd"].task[:, 0, 2].mean()
    return [
        Claim(
            "y error is the largest task axis (LWPR rows of Table 2)",
            "6 of 6 rows (Table 2)",
            f"{sum(y_largest)} of {len(y_largest)} rows",
            all(y_largest),
        ),
        Claim(
            "PD's worst axis is z (no gravity compensation)",
            "Fig. 3",
            "PD x/y/z " + " / ".join(f"{v:.2f}" for v in pd_task) + " mm",
            bool(np.argmax(pd_task) == 2),
        ),
        Claim(
            "LWPR-FF (RBD) has a much smaller z error than PD from the first cycle",
            "Fig. 3",
            f"{rbd_z:.2f} vs {pd_task[2]:.2f} mm",
            rbd_z < MUCH_SMALLER * pd_task[2],
        ),
    ]


def claims(series: dict[str, Series]) -> list[Claim]:
    """The paper's eleven checked statements (Tables 1-2, Figs. 2-3, Sec. 5.3).

    :param series: by label: ``pd``, ``ff``, ``ct`` and ``lwpr-<init>`` for each init.
    """
    fixed = _fixed_and_init_claims(series)
    return fixed[:-1] + _task_space_claims(series) + fixed[-1:]


def payload_claims(series: dict[str, Series], payload_cycle: int) -> list[Claim]:
    """The robustness experiment's expectations (beyond the paper): a payload the nominal
    model does not know changes FF's error for good (by more than :data:`LASTING_CHANGE`), and
    LWPR-FF learns it away (recovers more than :data:`READAPT_SHARE` of the jump).

    :param series: by label: ``ff-payload`` and ``lwpr-rbd-payload``.
    :param payload_cycle: the cycle at whose start the payload was added.
    """
    k = payload_cycle
    ff = series["ff-payload"].task_avg.mean(axis=0)
    lw = series["lwpr-rbd-payload"].task_avg.mean(axis=0)
    jump = lw[k] - lw[k - 1]
    recovered = (lw[k] - lw[-1]) / jump if jump > 0 else float("nan")
    return [
        Claim(
            "a payload changes FF's error and it stays changed",
            "(beyond the paper: jumps and stays)",
            f"{ff[k - 1]:.2f} -> {ff[k]:.2f} -> {ff[-1]:.2f} mm",
            abs(ff[-1] - ff[k - 1]) > LASTING_CHANGE * ff[k - 1],
        ),
        Claim(
            "FF's error grows with the payload",
            "(beyond the paper: jumps)",
            f"{ff[k - 1]:.2f} -> {ff[k]:.2f} mm",
            ff[k] > ff[k - 1],
        ),
        Claim(
            f"LWPR-FF re-adapts to the payload (recovers > {READAPT_SHARE:.0%} of the jump)",
            "(beyond the paper: re-adapts)",
            f"{lw[k - 1]:.2f} -> {lw[k]:.2f} -> {lw[-1]:.2f} mm ({recovered:.0%} recovered)",
            bool(recovered > READAPT_SHARE),
        ),
    ]
