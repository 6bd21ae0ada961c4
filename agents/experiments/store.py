"""The results store of a sweep: one row per (run, cycle), every description field a column.

Each finished run is one Parquet part file ``OUT/store/<label>_seed<k>.parquet``, written under
a temporary name and renamed into place, so the store never holds half a run.
:func:`load_results` reads them all into one pandas DataFrame; :func:`export_csv` writes it as
CSV. Needs ``pyarrow`` and ``pandas`` (the ``scale`` extra).

Columns: ``key, name, label, agent, env_id, seed, cycles, code_version``; the agent options as
``opt.<name>`` and the env kwargs as ``env.<name>`` (numbers, strings and bools as they are,
anything else as JSON text), ``payload_schedule`` and ``babbling`` as JSON text, then per cycle
``cycle``, ``rms_joint_deg_1..3``, ``rms_joint_deg_avg``, ``rms_task_mm_x/y/z``,
``rms_task_mm_avg`` (from the encoders, as the paper's tables), the same four with ``_link``
after the metric's name (``rms_joint_deg_link_1``, ...: the simulator's true link state),
``rfs_1..3`` (receptive fields, null for fixed controllers), and per run ``wall_time_s`` and
``termination``.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import TYPE_CHECKING, Any

from agents.experiments.provenance import code_version
from agents.files import CorruptFileError, atomic_path, check_output_path, path_in
from agents.optional import require

if TYPE_CHECKING:
    import pandas as pd

    from agents.experiments.sweep import RunRecord

STORE_DIR = "store"
#: Per-cycle metrics as in :class:`agents.experiments.runner.CycleMetrics`: ``(field, columns)``,
#: a list field as one column per joint or axis, then its mean.
_PER_CYCLE = (
    ("rms_joint_deg", ("1", "2", "3")),
    ("rms_task_mm", ("x", "y", "z")),
    ("rms_joint_deg_link", ("1", "2", "3")),
    ("rms_task_mm_link", ("x", "y", "z")),
)
METRICS = (
    *(name for field, parts in _PER_CYCLE for name in (*(f"{field}_{p}" for p in parts),
                                                       f"{field}_avg")),
    *(f"rfs_{j}" for j in (1, 2, 3)),
)  # fmt: skip


def _scalar(value: Any) -> Any:
    if value is None or isinstance(value, bool | int | float | str):
        return value
    return json.dumps(value, sort_keys=True, default=str)


def rows(record: RunRecord) -> list[dict[str, Any]]:
    """The store's rows of one run, one per scored cycle."""
    spec, run = record.spec, record.run
    desc = spec.description()
    base: dict[str, Any] = {
        "key": record.key,
        "name": spec.name,
        "label": spec.label,
        "agent": spec.agent,
        "env_id": spec.env_id,
        "seed": spec.seed,
        "cycles": spec.cycles,
        "code_version": code_version(),
        "payload_schedule": json.dumps(desc["payload_schedule"], sort_keys=True),
        "babbling": json.dumps(desc["babbling"], sort_keys=True),
    }
    base.update({f"opt.{k}": _scalar(v) for k, v in sorted(spec.options.items())})
    base.update({f"env.{k}": _scalar(v) for k, v in sorted(spec.env_kwargs.items())})
    out = []
    for c in run["cycles"]:
        values = [v for field, _ in _PER_CYCLE for v in (*c[field], c[f"{field}_avg"])]
        values += c["num_rfs"] or [None, None, None]
        row = {**base, "cycle": c["cycle"], **dict(zip(METRICS, values, strict=True))}
        row["wall_time_s"] = run["wall_time_s"]
        row["termination"] = run["termination"]
        out.append(row)
    return out


def write_part(out: str | Path, record: RunRecord) -> Path:
    """Write one run's rows to ``OUT/store/<name>.parquet`` atomically."""
    pa = require("pyarrow", "the results store")
    pq = require("pyarrow.parquet", "the results store")

    path = path_in(Path(out) / STORE_DIR, f"{record.spec.name}.parquet", "store part")
    table = pa.Table.from_pylist(rows(record))
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp)
    return path


def load_results(directory: str | Path) -> pd.DataFrame:
    """Every run's rows of the store in ``directory`` (a sweep folder), one DataFrame.

    :param directory: the sweep folder (holding ``store/``) or the ``store`` folder itself.
    :raises FileNotFoundError: when there is no part file.
    :raises CorruptFileError: naming a part that cannot be read, and how to rebuild it.
    """
    pd = require("pandas", "reading the results store")
    ArrowException = require("pyarrow", "reading the results store").ArrowException

    folder = Path(directory)
    if (folder / STORE_DIR).is_dir():
        folder = folder / STORE_DIR
    parts = sorted(folder.glob("*.parquet"))
    if not parts:
        raise FileNotFoundError(f"no results store (*.parquet) in {str(folder)!r}")
    frames = []
    for p in parts:
        try:
            frames.append(pd.read_parquet(p))
        except (ArrowException, OSError, ValueError) as err:
            raise CorruptFileError(
                f"store part {str(p)!r} cannot be read ({type(err).__name__}: {err}); delete it "
                "and run the sweep again with --resume to rebuild it from its record"
            ) from err
    return pd.concat(frames, ignore_index=True).sort_values(["name", "cycle"], ignore_index=True)


def export_csv(directory: str | Path, path: str | Path) -> Path:
    """Write :func:`load_results` of ``directory`` as CSV at ``path`` (atomically)."""
    dest = check_output_path(path)
    frame = load_results(directory)
    with atomic_path(dest) as tmp:
        frame.to_csv(tmp, index=False)
    return dest
