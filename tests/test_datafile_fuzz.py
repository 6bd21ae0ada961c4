"""Structure-aware fuzzing of every JSON and TOML format the project reads: plant presets,
residual-policy metadata, sweep files and run records. Each valid document is mutated (a node
replaced by a value of another type or range, a key removed or added, nesting deepened, the
text cut or a byte changed) by a seeded generator; every mutant must be refused with a
``ValueError`` or, when it is still valid, load. Nothing else (no ``TypeError``,
``KeyError``, ``OverflowError``, ``RecursionError``, no import) may come out."""

from __future__ import annotations

import json
import math
import random
import shutil
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from agents import ControlSpec, make_agent
from agents.experiments.run_record import read_record
from agents.experiments.runspec import RunSpec
from agents.experiments.sweep import RunRecord, load_record, save_record
from agents.experiments.sweepfile import read_sweep_file, specs_from_fields
from agents.residual.agent import POLICY_DIR
from agents.residual.policy import META_FILE
from crs_gym.presets import load_plant, preset_path

N_MUTANTS = 300
SPEC = ControlSpec(dt=1e-3, v_max=np.full(3, 32.0))
BIG = 10**400  # written as 400 digits
#: Values a mutated node takes: other types, out-of-range numbers, hostile strings.
POOL: list[Any] = [
    None, True, False, 0, -1, 1, 2**63, -(2**70), BIG, 0.5, -1e300, 1e308, math.inf, -math.inf,
    math.nan, "", "x", "../../escaped", "a/b", "this:crs_gym/A460Figure8-v0", "/dev/zero",
    "crs_gym/A460Circle-v0", [], {}, [1, 2, 3], [[[[1]]]], {"a": {"b": 1}}, ["x"] * 50,
]  # fmt: skip


def _paths(node: Any, at: tuple = ()) -> Iterator[tuple]:
    yield at
    if isinstance(node, dict):
        for k, v in node.items():
            yield from _paths(v, (*at, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from _paths(v, (*at, i))


def _set(doc: Any, at: tuple, value: Any) -> Any:
    if not at:
        return value
    parent = doc
    for k in at[:-1]:
        parent = parent[k]
    parent[at[-1]] = value
    return doc


def _get(doc: Any, at: tuple) -> Any:
    for k in at:
        doc = doc[k]
    return doc


def mutate(doc: Any, rng: random.Random) -> tuple[str, Any]:
    """One structure-aware mutation of a copy of ``doc``: (what was done, the new tree)."""
    doc = json.loads(json.dumps(doc))
    paths = list(_paths(doc))
    at = rng.choice(paths)
    kind = rng.randrange(6)
    if kind == 0:  # another value
        value = rng.choice(POOL)
        return f"set {at} = {str(value)[:30]}", _set(doc, at, json.loads(json.dumps(value)))
    if kind == 1:  # a number nudged out of range
        node = _get(doc, at)
        value = rng.choice([-1, 0, 10**19, 1e-300, 1e300, -0.0, math.inf, math.nan])
        if isinstance(node, int | float) and not isinstance(node, bool):
            value = rng.choice([node * 1e200, -node, node + 0.5, value])
        return f"number {at} = {value}", _set(doc, at, value)
    parent_at = at[:-1] if at else at
    parent = _get(doc, parent_at)
    if kind == 2 and isinstance(parent, dict) and at:  # a key removed
        del parent[at[-1]]
        return f"delete {at}", doc
    if kind == 3 and isinstance(parent, dict):  # a key added
        parent[rng.choice(["extra", "path", "env", "label", "trace"])] = rng.choice(POOL)
        return f"add key under {parent_at}", doc
    if kind == 4:  # nesting deepened
        value: Any = _get(doc, at)
        for _ in range(rng.choice([2, 40, 200])):  # deeper still: _deep_json, _deep_toml
            value = [value]
        return f"nest {at}", _set(doc, at, value)
    # a container's type changed
    node = _get(doc, at)
    value = list(node.values()) if isinstance(node, dict) else {"0": node}
    return f"retype {at}", _set(doc, at, value)


def _bytes_mutation(text: str, rng: random.Random) -> str:
    data = bytearray(text.encode())
    if rng.random() < 0.5:
        return data[: rng.randrange(len(data))].decode("utf-8", "replace")
    i = rng.randrange(len(data))
    data[i] = rng.choice(b'{}[]",:=0.9e-\\"\n')
    return data.decode("utf-8", "replace")


def _deep_json(text: str) -> str:
    """``text`` inside 5,000 lists: deeper than any parser's recursion limit."""
    return "[" * 5000 + text + "]" * 5000


def _deep_toml(text: str) -> str:
    return text + "deep = " + "[" * 5000 + "]" * 5000 + "\n"


def _json(doc: Any) -> str:
    return json.dumps(doc)  # NaN, Infinity, 400-digit ints: written as a crafted file would


def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if v is None:
        return '""'  # TOML has no null
    if isinstance(v, float):
        return (
            "nan"
            if math.isnan(v)
            else ("inf" if v == math.inf else "-inf" if v < -1e308 else repr(v))
        )
    if isinstance(v, int):
        return str(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, list):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return "{" + ", ".join(f"{json.dumps(str(k))} = {_toml_value(x)}" for k, x in v.items()) + "}"


def _toml(doc: Any) -> str:
    if not isinstance(doc, dict):
        return f"value = {_toml_value(doc)}\n"
    return "".join(f"{json.dumps(str(k))} = {_toml_value(v)}\n" for k, v in doc.items())


def fuzz(
    doc: Any,
    write: Callable[[str], None],
    load: Callable[[], object],
    dump: Callable[[Any], str],
    deep: Callable[[str], str],
) -> dict[str, int]:
    """Load :data:`N_MUTANTS` mutants of ``doc``; return the count of each outcome. Any
    exception but ValueError fails the test with the mutation that caused it."""
    rng = random.Random(22)
    outcomes = {"refused": 0, "loaded": 0}
    for i in range(N_MUTANTS):
        what, tree = mutate(doc, rng)
        text = dump(tree)
        if i % 5 == 4:
            what, text = "bytes", _bytes_mutation(text, rng)
        elif i % 11 == 10:
            what, text = "deep", deep(text)
        write(text)
        try:
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                load()
        except ValueError:
            outcomes["refused"] += 1
        except Exception as err:  # anything else is what the test looks for
            pytest.fail(f"mutant {i} ({what}) raised {type(err).__name__}: {err}")
        else:
            outcomes["loaded"] += 1
    return outcomes


def test_fuzzed_plant_presets(tmp_path: Path) -> None:
    doc = json.loads(preset_path("paper").read_text())
    doc["base"] = "ideal"
    path = tmp_path / "plant.json"
    out = fuzz(doc, path.write_text, lambda: load_plant(path), _json, _deep_json)
    assert out["refused"] > N_MUTANTS // 3 and out["loaded"] > 0, out


def test_fuzzed_policy_metadata(tmp_path: Path) -> None:
    folder = tmp_path / "policy"
    shutil.copytree(POLICY_DIR / "residual_ff", folder)
    doc = json.loads((folder / META_FILE).read_text())
    out = fuzz(
        doc,
        (folder / META_FILE).write_text,
        lambda: make_agent("residual", SPEC, path=folder),
        _json,
        _deep_json,
    )
    assert out["refused"] > N_MUTANTS // 3 and out["loaded"] > 0, out


def test_fuzzed_sweep_files(tmp_path: Path) -> None:
    doc = {
        "agent": "lwpr-ff",
        "options": {"init": "rbd", "kp": [100.0, 90.0, 80.0]},
        "env_id": "crs_gym/A460Figure8-v0",
        "env_kwargs": {"Tc": 4.0, "sensor_noise": 1.0},
        "cycles": 2,
        "seeds": [0, 5],
        "payload_schedule": {"1": 1.0},
        "babbling": {"n_points": 1000},
        "grid": {"options.init": ["rbd", "gravity"], "env_kwargs.Tc": [4.0, 8.0]},
        "runs": [{"label": "lwpr"}, {"label": "pd", "agent": "pd", "options": {}}],
    }
    path = tmp_path / "sweep.toml"
    out = fuzz(
        doc, path.write_text, lambda: specs_from_fields(read_sweep_file(path)), _toml, _deep_toml
    )
    assert out["refused"] > N_MUTANTS // 3 and out["loaded"] > 0, out


def test_fuzzed_run_records(tmp_path: Path) -> None:
    spec = RunSpec("lwpr", "lwpr-ff", {"init": "rbd"}, env_kwargs={"Tc": 2.0})
    cycles = [
        {"cycle": c, "rms_joint_deg": [1.0, 2.0, 3.0], "rms_joint_deg_avg": 2.0,
         "rms_task_mm": [1.0, 1.5, 2.0], "rms_task_mm_avg": 1.5, "num_rfs": [10, 12, 9]}
        for c in range(2)
    ]  # fmt: skip
    run = {"cycles": cycles, "config": {"seed": 0}, "wall_time_s": 3.0, "termination": None}
    path = save_record(tmp_path, RunRecord(spec, "key", run), {"init": "rbd"})
    doc = json.loads(path.read_text())

    def load() -> None:
        read_record(path)
        record, why = load_record(tmp_path, spec, "key")  # never raises: reruns instead
        assert (record is None) == (why is not None) or why is None

    out = fuzz(doc, path.write_text, load, _json, _deep_json)
    assert out["refused"] > N_MUTANTS // 3 and out["loaded"] > 0, out
