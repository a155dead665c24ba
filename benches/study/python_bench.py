"""Times of the Python module on the table of `cargo bench --bench study`
(target/study-20000.csv over target/study-base.json): `head_impact.study` in one process (the
result DataFrame built included; the input DataFrame read beforehand), and the same table on a
Dask LocalCluster of one and of two worker processes, each worker on one core
(HEAD_IMPACT_SOLVER__MAX_CONCURRENT=1), their runs alternating. Prints one JSON line of
medians (s). Run by benches/study/run.sh."""

import json
import pathlib
import statistics
import sys
import time

import pandas as pd

import head_impact

ROOT = pathlib.Path(__file__).resolve().parents[2]
RUNS = int(sys.argv[1]) if len(sys.argv) > 1 else 5
table = pd.read_csv(ROOT / "target" / "study-20000.csv")
base = json.loads((ROOT / "target" / "study-base.json").read_text())


def solve(partition):
    return head_impact.study(partition, base=base)


def variant(k):
    """The table with its velocities moved by k parts in 1e9: distinct rows in every run, so
    that no run is served by the cache a previous one filled."""
    moved = table.copy()
    moved["impactor.velocity"] = moved["impactor.velocity"] * (1.0 + k * 1e-9)
    return moved


counter = [0]


def median_time(run, runs):
    times = []
    for _ in range(runs):
        counter[0] += 1
        rows = variant(counter[0])
        started = time.perf_counter()
        run(rows)
        times.append(time.perf_counter() - started)
    return statistics.median(times), times


def main():
    # Worker processes import this file: the work runs only in the main one.
    figures = {"rows": len(table)}
    figures["python"], figures["python_runs"] = median_time(solve, RUNS)
    assert (solve(table)["problem"] == "").all()

    import dask.dataframe as dd
    import distributed

    single = solve(table)
    meta = single.iloc[:0]

    def cluster(workers):
        return distributed.LocalCluster(
            n_workers=workers,
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            env={"HEAD_IMPACT_SOLVER__MAX_CONCURRENT": "1"},
        )

    # Both clusters stay up and their runs alternate, so that the machine's drift over the
    # minutes of the bench falls on both alike (the idle cluster's processes only wait).
    with cluster(1) as one, cluster(2) as two, distributed.Client(
        one
    ) as client_1, distributed.Client(two) as client_2:
        clients = {1: client_1, 2: client_2}
        for workers, client in clients.items():
            client.wait_for_workers(workers)
            client.run(lambda: head_impact.study([{"impactor.velocity": 5.0}], base=base))

        def run(rows, workers):
            # Two partitions a worker on two workers: enough to balance them, and more tasks
            # cost the scheduler more than they balance.
            frame = dd.from_pandas(rows, npartitions=4)
            return frame.map_partitions(solve, meta=meta).compute(scheduler=clients[workers])

        # One untimed run on each: a worker's first table also loads the modules it runs,
        # which is not the rate measured.
        for workers in (1, 2):
            run(table, workers)
        times = {1: [], 2: []}
        for _ in range(RUNS):
            for workers in (1, 2):
                counter[0] += 1
                rows = variant(counter[0])
                started = time.perf_counter()
                run(rows, workers)
                times[workers].append(time.perf_counter() - started)
        for workers in (1, 2):
            figures[f"dask_{workers}"] = statistics.median(times[workers])
            figures[f"dask_{workers}_runs"] = times[workers]
            # The cluster's rows are the single process's.
            answered = run(table, workers).sort_index()
            pd.testing.assert_frame_equal(answered, single, check_exact=True)
    print(json.dumps(figures))


if __name__ == "__main__":
    main()
