"""The paper's published numbers ("On-line Dynamic Model Learning for Manipulator Control",
Sec. 5.3), each with the table, figure or passage it comes from.

Only values printed in the paper are here; the thresholds by which a qualitative statement is
judged live with the claims (:mod:`agents.experiments.paper.claims`).
"""

from __future__ import annotations

#: Table 1, "FF vs CT RMS Joint Space Error (deg)": joints 1, 2, 3 and their average.
TABLE1 = {"ff": (1.75, 0.88, 1.51, 1.38), "ct": (1.82, 1.05, 1.78, 1.55)}

#: Table 2, "LWPR Initialization - Task Space Error" (mm): x, y, z and their average, in the
#: first ("Initial") and the last ("Final") cycle of the 50.
TABLE2 = {
    ("rbd", "first"): (5.21, 19.45, 0.51, 8.39),
    ("rbd", "last"): (4.17, 14.33, 0.35, 6.28),
    ("gravity", "first"): (6.55, 19.91, 0.78, 9.08),
    ("gravity", "last"): (4.21, 15.12, 0.37, 6.57),
    ("mb", "first"): (4.78, 16.54, 0.52, 7.28),
    ("mb", "last"): (4.20, 14.25, 0.33, 6.26),
}

#: Sec. 5.3, "Initialization Technique": motor-babbling points used to initialise LWPR.
BABBLING_POINTS = 50_000
#: Sec. 5.3: learning cycles of the initialisation experiment (Fig. 2, Table 2).
LEARNING_CYCLES = 50
#: Sec. 5.3, "Comparison with PD Control": the figure-8's period (s), Fig. 3.
TC_S = 8.0


def table2_final_spread() -> float:
    """Spread of Table 2's final average errors over their mean (0.05: "all converge")."""
    finals = [TABLE2[(init, "last")][3] for init in ("rbd", "gravity", "mb")]
    return (max(finals) - min(finals)) / (sum(finals) / len(finals))


def table2_gain(init: str) -> float:
    """Table 2's learning gain of ``init`` (``rbd``, ``gravity``, ``mb``): final over initial
    average task error, 0.75 / 0.72 / 0.86 for RBD / gravity / MB."""
    return TABLE2[(init, "last")][3] / TABLE2[(init, "first")][3]
