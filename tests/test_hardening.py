"""Crafted names, env ids and data files: each reproducer is refused with
one ``ValueError`` (one line and exit code 2 on the command line), a system failure is one line
and exit code 1, and nothing is written outside its folder or imported from a data file."""

from __future__ import annotations

import errno
import json
import os
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

from agents import ControlSpec, make_agent
from agents.experiments.commands import babble, sweep
from agents.experiments.commands._common import make_parser, run_command
from agents.experiments.paper import babbling_model
from agents.experiments.runspec import RunSpec, run_key
from agents.experiments.sweep import RunRecord, load_record, record_path, save_record
from agents.experiments.sweepfile import MAX_RUNS, read_sweep_file, specs_from_fields
from agents.experiments.train_residual import TrainConfig
from agents.files import check_name, staged_dir
from agents.residual.agent import POLICY_DIR
from agents.residual.policy import META_FILE
from crs_gym.presets import load_plant

SPEC = ControlSpec(dt=1e-3, v_max=np.full(3, 32.0))
ENV = "crs_gym/A460Figure8-v0"
PROBE_MODULE = "crs_gym_probe_module"


def one_line_error(capsys: pytest.CaptureFixture[str], *parts: str) -> str:
    err = capsys.readouterr().err
    assert err.count("\n") == 1, err
    for part in parts:
        assert part in err, err
    return err


# ------------------------------------------------------------------ names that become paths
@pytest.mark.parametrize("label", ["../../escaped", "a/b", "..", ".hidden", "x y", "a\\b", ""])
def test_a_sweep_label_that_is_not_a_file_name_is_refused(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], label: str
) -> None:
    out = tmp_path / "a" / "b" / "out"
    args = ["run", "--set", "agent=pd", "--set", f"label={label!r}", "--out", str(out)]
    assert sweep.main([*args, "--no-progress"]) == 2
    one_line_error(capsys, "cannot name a file")
    written = sorted(p.name for p in tmp_path.rglob("*") if p.is_file())
    assert written == [], written  # neither a record, a store part nor a provenance file


def test_a_sweep_file_label_or_grid_value_with_a_separator_is_refused(tmp_path: Path) -> None:
    bad = tmp_path / "s.toml"
    bad.write_text('agent = "pd"\nlabel = "../../escaped"\n')
    with pytest.raises(ValueError, match=r"field 'label'.*cannot name a file"):
        specs_from_fields(read_sweep_file(bad), str(bad))
    grid = {"agent": "pd", "grid": {"options.base": ["../up"]}}
    with pytest.raises(ValueError, match=r"run label 'pd_base=\.\./up' cannot name a file"):
        specs_from_fields(grid)


def test_a_run_spec_refuses_a_label_that_would_leave_its_folder() -> None:
    with pytest.raises(ValueError, match=r"run label '\.\./x' cannot name a file"):
        RunSpec("../x", "pd")
    assert check_name("lwpr-ff_init=rbd_Tc=4.0_kp=1,2", "label")  # grid labels still pass
    assert check_name("tc-6~lwpr-rbd", "label")  # sensitivity labels too


def test_a_list_grid_value_becomes_a_file_safe_label() -> None:
    specs = specs_from_fields({"agent": "pd", "grid": {"options.kp": [[100.0, 90.0, 80.0]]}})
    assert [s.name for s in specs] == ["pd_kp=100.0,90.0,80.0_seed0"]


# ------------------------------------------------------------------ env ids from data
@pytest.fixture
def probe_module(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    """A module that leaves a marker file when it is imported (and must never be)."""
    marker = tmp_path / "imported"
    (tmp_path / f"{PROBE_MODULE}.py").write_text(f"open({str(marker)!r}, 'w').write('imported')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    monkeypatch.setenv("PYTHONPATH", f"{tmp_path}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
    yield marker
    sys.modules.pop(PROBE_MODULE, None)


def test_babble_refuses_a_module_env_id(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], probe_module: Path
) -> None:
    args = ["--env", f"{PROBE_MODULE}:{ENV}", "--points", "100", "--out", str(tmp_path / "b.npz")]
    assert babble.main([*args, "--no-progress"]) == 2
    one_line_error(capsys, "is not a registered crs_gym env id")
    assert not probe_module.exists()


def test_a_sweep_refuses_a_module_env_id(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], probe_module: Path
) -> None:
    file = tmp_path / "s.toml"
    file.write_text(f'agent = "pd"\nenv_id = "{PROBE_MODULE}:{ENV}"\nenv_kwargs = {{ Tc = 2.0 }}\n')
    out = tmp_path / "out"
    assert sweep.main(["run", str(file), "--out", str(out), "--workers", "1", "--no-progress"]) == 2
    one_line_error(capsys, "field 'env_id'", "is not a registered crs_gym env id")
    assert not probe_module.exists()


def _record_run() -> dict:
    cycle = {
        "cycle": 0,
        "rms_joint_deg": [1.0, 2.0, 3.0],
        "rms_joint_deg_avg": 2.0,
        "rms_task_mm": [1.0, 1.0, 1.0],
        "rms_task_mm_avg": 1.0,
        "num_rfs": None,
    }
    return {"cycles": [cycle], "config": {}, "wall_time_s": 1.5, "termination": None}


def test_babbling_model_refuses_a_record_with_a_module_env_id(
    tmp_path: Path, probe_module: Path
) -> None:
    spec = RunSpec("lwpr-mb", "lwpr-ff", {"init": "mb"}, ENV, {"Tc": 2.0})
    path = save_record(tmp_path, RunRecord(spec, "k", _record_run()), {"babble_data": "b.npz"})
    (tmp_path / "babbling").mkdir()
    (tmp_path / "babbling" / "b.npz").write_bytes(b"")
    doc = json.loads(path.read_text())
    doc["description"]["env_id"] = f"{PROBE_MODULE}:{ENV}"
    path.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match=r"description\.env_id.*not a registered crs_gym env id"):
        babbling_model.recorded_runs(tmp_path)
    assert not probe_module.exists()


def test_training_refuses_a_module_env_id_and_no_hidden_layer() -> None:
    with pytest.raises(ValueError, match="not a registered crs_gym env id"):
        TrainConfig(env_id=f"{PROBE_MODULE}:{ENV}")
    for arch in ((0,), (), (128, -1)):
        with pytest.raises(ValueError, match="net_arch"):
            TrainConfig(net_arch=arch)


# ------------------------------------------------------------------ crafted data files
def _plant(tmp_path: Path, text: str) -> Path:
    path = tmp_path / "plant.json"
    path.write_text(text)
    return path


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ('{"parameters": {"stiffness": ' + "9" * 400 + "}}", "more digits"),
        ('{"parameters": {"stiffness": 1e400}}', "finite number"),
        ('{"parameters": {"stiffness": NaN}}', "NaN is not a number"),
        ('{"parameters": {"stiffness": ' + "[" * 50_000 + "]" * 50_000 + "}}", "nesting"),
        ('{"parameters": {"stiffness": ' + "[" * 40 + "1" + "]" * 40 + "}}", "nesting"),
        ('{"parameters": {"stiffness": "stiff"}}', "parameters.stiffness"),
        ('{"parameters": {"stiffness": {"unit": "N m/rad"}}}', "parameters.stiffness"),
    ],
    ids=["400-digits", "1e400", "nan", "deep", "deeper-than-limit", "string", "no-value"],
)
def test_a_crafted_plant_file_is_one_value_error(tmp_path: Path, text: str, message: str) -> None:
    path = _plant(tmp_path, text)
    with pytest.raises(ValueError, match=message) as info:
        load_plant(path)
    assert str(path) in str(info.value)


def test_a_plant_path_to_a_device_or_a_fifo_is_refused(tmp_path: Path) -> None:
    link = tmp_path / "zero.json"
    link.symlink_to(os.devnull)
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    for path in (link, fifo):
        with pytest.raises(ValueError, match="is not a regular file"):
            load_plant(path)


def _policy(tmp_path: Path, edit) -> Path:
    folder = tmp_path / "policy"
    shutil.copytree(POLICY_DIR / "residual_ff", folder)
    meta = json.loads((folder / META_FILE).read_text())
    text = edit(meta)
    (folder / META_FILE).write_text(text if isinstance(text, str) else json.dumps(meta))
    return folder


@pytest.mark.parametrize(
    ("edit", "message"),
    [
        (lambda m: m.update(env="figure-8"), r"field 'env'='figure-8' must be a mapping"),
        (lambda m: m["normalizer"].update(epsilon=float("inf")), "Infinity is not a number"),
        (lambda m: m["normalizer"].update(epsilon=1e300), r"'epsilon'=1e\+300 must be a finite"),
        (lambda m: m["clock"].update(n_lead=float("inf")), "Infinity is not a number"),
        (lambda m: json.dumps(m).replace('"n_lead": 1000', '"n_lead": 1e400'), "finite number"),
        (lambda m: m["clock"].update(n_lead=10**400), "more digits"),
        (lambda m: m["clock"].update(n_lead=2.5), r"'n_lead'=2.5 must be an int"),
        (
            lambda m: m.update(
                extra=[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[1]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]
            ),
            "nesting",
        ),
        (lambda m: m.update(reference_probe={"x": [0, 0, 0]}), "reference_probe"),
    ],
    ids=[
        "env-not-object",
        "epsilon-inf",
        "epsilon-huge",
        "n_lead-inf",
        "n_lead-1e400",
        "n_lead-400-digits",
        "n_lead-float",
        "deep",
        "probe-key",
    ],
)
def test_crafted_policy_metadata_is_one_value_error(tmp_path: Path, edit, message: str) -> None:
    folder = _policy(tmp_path, edit)
    assert '"n_lead": 1000' in (POLICY_DIR / "residual_ff" / META_FILE).read_text()
    with pytest.raises(ValueError, match=message) as info:
        make_agent("residual", SPEC, path=folder)
    assert "train.json" in str(info.value)


def test_a_sweep_too_large_is_refused_before_anything_is_built() -> None:
    with pytest.raises(ValueError, match=f"10000000 seeds; at most {MAX_RUNS}"):
        specs_from_fields({"agent": "pd", "seeds": 10_000_000})
    grid = {f"options.k{i}": list(range(10)) for i in range(9)}  # 1e9 points
    with pytest.raises(ValueError, match=f"1000000000 points x 1 runs .* {MAX_RUNS} runs"):
        specs_from_fields({"agent": "pd", "grid": grid})
    runs = [{"label": f"r{i}", "agent": "pd", "seeds": 2} for i in range(MAX_RUNS // 2 + 1)]
    with pytest.raises(ValueError, match="runs and seeds make more than"):
        specs_from_fields({"runs": runs})


def test_a_sweep_file_that_is_not_a_regular_bounded_file_is_refused(tmp_path: Path) -> None:
    fifo = tmp_path / "fifo.toml"
    os.mkfifo(fifo)
    big = tmp_path / "big.toml"
    big.write_text("# " + "x" * (2 << 20) + "\n")
    deep = tmp_path / "deep.toml"
    deep.write_text("a = " + "[" * 5000 + "]" * 5000 + "\n")
    inf = tmp_path / "inf.toml"
    inf.write_text('agent = "pd"\nenv_kwargs = { Tc = inf }\n')
    cases = [(tmp_path, "not a regular file"), (fifo, "not a regular file"),
             (Path(os.devnull), "not a regular file"), (big, "larger than"),
             (deep, "nesting"), (inf, "finite number")]  # fmt: skip
    if Path("/proc/self").is_dir():
        cases.append((Path("/proc/self"), "not a regular file"))
    for path, message in cases:
        with pytest.raises(ValueError, match=message):
            read_sweep_file(path)


def test_a_run_input_that_is_a_device_a_fifo_or_a_whole_tree_is_refused(tmp_path: Path) -> None:
    fifo = tmp_path / "fifo"
    os.mkfifo(fifo)
    tree = tmp_path / "tree"
    for i in range(70):
        (tree / f"d{i % 7}").mkdir(parents=True, exist_ok=True)
        (tree / f"d{i % 7}" / f"f{i}").write_text("x")
    paths = [os.devnull, str(fifo), str(tree)]
    if Path("/proc/self").is_dir():
        paths.append("/proc/self")
    for path in paths:
        spec = RunSpec("res", "residual", {"path": path})
        with pytest.raises(ValueError, match=r"regular file|more than 64 files"):
            run_key(spec, spec.options)


@pytest.mark.parametrize("content", ["[]", '"a string"', '{"format": "crs-gym run rec', "{}"])
def test_resume_reruns_a_record_that_cannot_be_read_and_says_why(
    tmp_path: Path, content: str
) -> None:
    spec = RunSpec("pd", "pd", env_kwargs={"Tc": 2.0})
    path = record_path(tmp_path, spec)
    path.parent.mkdir(parents=True)
    path.write_text(content)
    record, why = load_record(tmp_path, spec, run_key(spec, {}))
    assert record is None
    assert why is not None and str(path) in why


def test_resume_reuses_a_good_record_and_refuses_a_trace_outside_its_folder(
    tmp_path: Path,
) -> None:
    spec = RunSpec("pd", "pd", env_kwargs={"Tc": 2.0})
    key = run_key(spec, {})
    path = save_record(tmp_path, RunRecord(spec, key, _record_run()), {})
    record, why = load_record(tmp_path, spec, key)
    assert why is None and record is not None and record.run == _record_run()
    doc = json.loads(path.read_text())
    doc["trace"] = "../../outside.npz"
    path.write_text(json.dumps(doc))
    record, why = load_record(tmp_path, spec, key)
    assert record is None and "field 'trace'" in why


# ------------------------------------------------------------------ system failures
def test_a_full_disk_is_one_line_and_exit_code_1(capsys: pytest.CaptureFixture[str]) -> None:
    def full(args: object) -> int:
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), "out/runs/pd_seed0.json")

    assert run_command(make_parser("x", "test"), full, []) == 1
    one_line_error(capsys, "No space left on device", "pd_seed0.json", "already written")


def test_a_corrupt_store_part_is_one_line_and_exit_code_1(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    (tmp_path / "store").mkdir()
    part = tmp_path / "store" / "pd_seed0.parquet"
    part.write_bytes(b"PAR1" + b"\x00" * 64 + b"PAR1")
    assert sweep.main(["export", str(tmp_path), "--csv", str(tmp_path / "r.csv")]) == 1
    one_line_error(capsys, str(part), "--resume")
    assert not (tmp_path / "r.csv").exists()


def test_staging_folders_a_killed_run_left_are_removed_on_the_next(tmp_path: Path) -> None:
    dest = tmp_path / "policy"
    stale = [tmp_path / ".policy.abcd1234.tmp", tmp_path / ".policy.wxyz9876.old"]
    for folder in stale:
        (folder / "inner").mkdir(parents=True)
    other = tmp_path / ".policy2.abcd1234.tmp"  # another destination's: kept
    other.mkdir()
    with staged_dir(dest) as stage:
        (stage / "train.json").write_text("{}")
    assert sorted(p.name for p in tmp_path.iterdir()) == [".policy2.abcd1234.tmp", "policy"]
