"""Acceptance 3: the same 20-run sweep on the local process pool and on a real local Ray cluster
(a head node and two worker nodes, each its own set of processes; no local_mode) stores
identical results."""

import os
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

os.environ["RAY_USAGE_STATS_ENABLED"] = "0"  # nothing leaves the machine
from ray.cluster_utils import Cluster  # noqa: E402

from legsim.sim.metrics import WALL_CLOCK_FIELDS  # noqa: E402

VOLATILE = {*WALL_CLOCK_FIELDS, "run_wall_s", "worker_pid"}  # compile_s too: a Ray worker may compile
SWEEP = ["sweep", "default", "--grid", "control.pid.kp=60:140:20", "--seeds", "4", "--duration", "0.2"]


@pytest.fixture(scope="module")
def cluster():
    """Head node without CPUs (it schedules only) and two one-CPU worker nodes."""
    c = Cluster(initialize_head=True, head_node_args={"num_cpus": 0, "include_dashboard": False})
    for _ in range(2):
        c.add_node(num_cpus=1)
    c.wait_for_nodes()
    yield c
    c.shutdown()


def sweep(*args: str, cwd: Path) -> tuple[list[dict], set[int]]:
    """The rows without their wall-clock columns, and the worker processes that ran them."""
    proc = subprocess.run([sys.executable, "-m", "legsim", *SWEEP, *args, "--out", str(cwd)], cwd=cwd,
                          capture_output=True, text=True, timeout=300,
                          env={**os.environ, "RAY_USAGE_STATS_ENABLED": "0"})
    assert proc.returncode == 0, proc.stderr
    folder = Path(proc.stdout.strip().splitlines()[-1])
    rows = pq.read_table(folder / "results.parquet").to_pylist()
    return [{k: v for k, v in r.items() if k not in VOLATILE} for r in rows], {r["worker_pid"] for r in rows}


def test_ray_cluster_and_local_pool_give_identical_results(cluster, tmp_path):
    on_ray, ray_workers = sweep("--ray", cluster.address, cwd=tmp_path)
    local, local_workers = sweep("--workers", "2", cwd=tmp_path)
    assert len(on_ray) == 20 and {r["status"] for r in on_ray} == {"ok"}
    assert on_ray == local
    assert len(ray_workers) >= 2 and len(local_workers) == 2  # both ran on more than one process
