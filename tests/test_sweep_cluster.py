"""The cluster path on one machine: a Ray cluster of a head and one more worker node, both on
127.0.0.1, runs a sweep through ``crs-gym sweep run --address`` with the same results as the
local backend.

``ray start`` resolves 127.0.0.1 to the machine's network address so that a node can be reached
from other machines; for a cluster that listens on loopback only, the head runs with Ray's
single-machine flag (``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0``) and the worker node's ``ray start``
keeps 127.0.0.1 as given. Every process the test starts is stopped by its process group.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from agents.experiments.store import load_results
from agents.experiments.sweep import run_sweep
from agents.experiments.sweepfile import specs_from_fields
from tests.test_sweep import SWEEP, _toml

ROOT = Path(__file__).resolve().parents[1]
LOOPBACK = {"RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER": "0"}
#: ``ray start`` for a worker node, keeping --node-ip-address=127.0.0.1 as given.
WORKER_START = (
    "import sys, ray._private.services as s; s.resolve_ip_for_localhost = lambda h: h; "
    "from ray.scripts.scripts import main; sys.argv[0] = 'ray'; main()"
)


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _alive_nodes(address: str, env: dict) -> list[str]:
    """The addresses of the cluster's live nodes, asked from a separate driver process."""
    code = (
        f"import ray; ray.init(address={address!r}, log_to_driver=False); "
        "print(','.join(n['NodeManagerAddress'] for n in ray.nodes() if n['Alive']))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120
    )
    lines = out.stdout.strip().splitlines()
    return [a for a in lines[-1].split(",") if a] if lines else []


@pytest.fixture
def cluster(tmp_path):
    """``HOST:PORT`` of a running two-node cluster on 127.0.0.1; stopped afterwards."""
    port = _free_port()
    address = f"127.0.0.1:{port}"
    temp_dir = tempfile.mkdtemp(prefix="ray")  # short: Ray's socket paths must stay short
    common = ["--node-ip-address=127.0.0.1", "--num-cpus=1", "--block", "--disable-usage-stats"]
    env = {**os.environ, **LOOPBACK}
    procs = []
    try:
        head = [
            "ray",
            "start",
            "--head",
            f"--port={port}",
            "--include-dashboard=false",
            f"--temp-dir={temp_dir}",
            *common,
        ]
        procs.append(
            subprocess.Popen(
                head,
                env=env,
                start_new_session=True,
                stdout=subprocess.DEVNULL,
                stderr=subprocess.DEVNULL,
            )
        )
        time.sleep(5)
        worker = [sys.executable, "-c", WORKER_START, "start", f"--address={address}", *common]
        procs.append(
            subprocess.Popen(
                worker, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL
            )
        )
        deadline = time.monotonic() + 120
        nodes: list[str] = []
        while len(nodes) < 2 and time.monotonic() < deadline:
            time.sleep(2)
            nodes = _alive_nodes(address, env)
        assert nodes == ["127.0.0.1", "127.0.0.1"], f"cluster nodes: {nodes}"
        yield address
    finally:
        for proc in reversed(procs):  # the worker node first, then the head
            os.killpg(proc.pid, signal.SIGTERM)
            proc.wait(timeout=120)


@pytest.mark.slow
def test_a_sweep_on_a_two_node_cluster_equals_the_local_backend(cluster, tmp_path) -> None:
    sweep_file = tmp_path / "s.toml"
    sweep_file.write_text(_toml(SWEEP))
    out = tmp_path / "cluster"
    cmd = [
        sys.executable,
        "scripts/sweep.py",
        "run",
        str(sweep_file),
        "--out",
        str(out),
        "--backend",
        "ray",
        "--address",
        cluster,
        "--no-progress",
    ]
    env = {**os.environ, **LOOPBACK, "PYTHONPATH": str(ROOT)}
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "8 of 8 runs" in proc.stdout
    local = run_sweep(
        specs_from_fields(SWEEP), tmp_path / "local", workers=1, store=True, progress=False
    )
    remote, here = load_results(out), load_results(tmp_path / "local")
    metrics = [c for c in here.columns if c.startswith(("rms_joint", "rms_task", "rfs_"))]
    assert len(here) == 16 and list(remote["key"]) == list(here["key"])
    assert remote[metrics].equals(here[metrics])
    assert len(local.records) == 8
