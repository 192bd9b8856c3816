"""harness.cosim.backends: the Dask backend leaves no temporary folder behind on its workers after a map."""
import tempfile

import pytest

from harness.campaigns.cases import grid
from harness.campaigns.runner import run_sweep
from harness.cosim.backends import DaskBackend

FAST = {"drive": "single-b0", "loop": "semi", "controller": "pid", "experiment": "step", "options": {"duration": 0.05}}


def _ours(tmp):
    """Folders in the workers' temporary directory other than the cluster's own scratch spaces."""
    return sorted(p.name for p in tmp.iterdir() if p.name != "scratch" and not p.name.startswith("dask-"))


@pytest.mark.slow
def test_a_dask_map_removes_the_fmu_copies_and_extracted_instances_of_its_workers(plant_fmu, tmp_path, monkeypatch):
    distributed = pytest.importorskip("distributed")
    tmp = tmp_path / "tmp"
    tmp.mkdir()
    monkeypatch.setenv("TMPDIR", str(tmp))  # the spawned workers' tempfile folder
    monkeypatch.setattr(tempfile, "tempdir", None)
    cases = grid(FAST, **{"gains.kp": [150.0, 300.0, 600.0]})
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  local_directory=str(tmp / "scratch")) as cluster, \
            distributed.Client(cluster) as client:
        backend = DaskBackend(client)
        seen = []
        for _ in range(2):  # a second map on the same workers materialises the FMU again
            table = run_sweep(cases, plant_fmu, backend)
            assert (table["status"] == "ok").all(), list(table["status"])
            seen.append(_ours(tmp))
        backend.close()  # a client passed in stays open for its owner
        assert client.status == "running"
    # no campaign-fmu-* copy and no extracted FMU (tmp*) left after each map (before the fix, one of each per worker)
    assert seen == [[], []]
