"""A 20,000-row study on a real Dask cluster (``distributed.LocalCluster``, two worker
processes), each partition solved by ``head_impact.study`` in its worker: every row equals the
single-process answer. The wall times of one process and of the cluster are printed (run
``pytest -s``); the speed ratios are measured in ``benches/python/study.py``, not asserted here.
"""

import time

import numpy as np
import pandas as pd
import pytest

import head_impact

dask = pytest.importorskip("dask")
distributed = pytest.importorskip("distributed")
import dask.dataframe as dd  # noqa: E402

RIGID_BASE = {
    "model": "rigid",
    "head": {"mass": 4.5, "velocity": 0.0},
    "impactor": {"mass": 5.0, "velocity": 5.0},
    "contact": {"radius": 0.03, "e0": 200000.0, "e_inf": 400000.0, "gamma": 0.6, "tau_eps": 0.001},
}
ROWS = 20_000


def design(rows: int, seed: int = 2026) -> pd.DataFrame:
    """A random design over the rigid model's fields (distinct rows, a few invalid ones)."""
    rng = np.random.default_rng(seed)
    table = pd.DataFrame(
        {
            "impactor.velocity": rng.uniform(1.0, 10.0, rows),
            "impactor.mass": rng.uniform(0.5, 10.0, rows),
            "contact.e0": 10 ** rng.uniform(4.5, 6.0, rows),
            "contact.gamma": rng.uniform(0.2, 1.0, rows),
        }
    )
    table["contact.e_inf"] = table["contact.e0"] * rng.uniform(1.0, 4.0, rows)
    # Every 1000th row is refused (gamma above 1): the problem travels through the cluster too.
    table.loc[::1000, "contact.gamma"] = 1.5
    return table


def solve_partition(partition: pd.DataFrame) -> pd.DataFrame:
    return head_impact.study(partition, base=RIGID_BASE)


def test_a_study_on_a_local_cluster_matches_one_process():
    table = design(ROWS)
    started = time.perf_counter()
    single = head_impact.study(table, base=RIGID_BASE)
    one_process = time.perf_counter() - started
    assert (single["problem"] != "").sum() == ROWS // 1000

    meta = solve_partition(table.iloc[:2]).iloc[:0]
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster, distributed.Client(cluster) as client:
        client.wait_for_workers(2)
        frame = dd.from_pandas(table, npartitions=4)
        started = time.perf_counter()
        clustered = frame.map_partitions(solve_partition, meta=meta).compute()
        on_cluster = time.perf_counter() - started
        workers = {w["id"] for w in client.scheduler_info()["workers"].values()}
    assert len(workers) == 2
    clustered = clustered.sort_index()
    assert list(clustered.index) == list(table.index)
    pd.testing.assert_frame_equal(clustered, single, check_exact=True)
    print(
        f"\n{ROWS} rows: one process {one_process:.2f} s, LocalCluster of 2 worker processes"
        f" {on_cluster:.2f} s (ratio {one_process / on_cluster:.2f})"
    )
