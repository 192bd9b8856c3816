"""harness.campaigns (runner, cases, backends, tables): cases, TOML, failed rows, streaming and resume, FMU reuse, local processes vs Dask."""
import json

import pytest

from harness.cosim.backends import DaskBackend, LocalBackend, worker_master
from harness.campaigns.cases import Case, grid, load_cases
from harness.campaigns.runner import run_case, run_sweep
from harness.campaigns.tables import read_rows, same_table

#: Cheap cases: a 0.15 s position step of the conventional drive without backlash, semi-closed PID.
FAST = {"drive": "single-b0", "loop": "semi", "controller": "pid", "experiment": "step", "options": {"duration": 0.15}}


def _cases():
    return grid(FAST, **{"gains.kp": [150.0, 300.0, 600.0]})


def test_case_key_is_stable_and_inputs_are_flat():
    a = Case.from_dict({**FAST, "gains": {"kp": 1.0}, "params": {"mesh.backlash": 1e-5}})
    b = Case.from_dict({**FAST, "params": {"mesh.backlash": 1e-5}, "gains": {"kp": 1.0}})
    assert a.key == b.key and len(a.key) == 12
    assert a.key != Case.from_dict(FAST).key
    row = a.inputs()
    assert row["gain.kp"] == 1.0 and row["param.mesh.backlash"] == 1e-5 and row["opt.duration"] == 0.15
    assert row["controller"] == "pid"
    with pytest.raises(ValueError, match="unknown case field.*colour"):
        Case.from_dict({"colour": "red"})


def test_grid_and_toml_give_the_same_cases(tmp_path):
    cases = grid(FAST, drive=["single-b0", "double"], **{"params.mesh.backlash": [0.0, 5e-6]})
    assert len(cases) == 4
    assert {c.params["mesh.backlash"] for c in cases} == {0.0, 5e-6}
    toml = tmp_path / "cases.toml"
    toml.write_text('''
[base]
drive = "single-b0"
loop = "semi"
controller = "pid"
experiment = "step"
[base.options]
duration = 0.15
[grid]
drive = ["single-b0", "double"]
"params.mesh.backlash" = [0.0, 5e-6]
''')
    assert [c.key for c in load_cases(toml)] == [c.key for c in cases]
    listed = tmp_path / "list.toml"
    listed.write_text('[base]\nexperiment = "rest"\n[[case]]\ndrive = "double"\n[[case]]\ndrive = "single-b5"\n'
                      '[case.gains]\nkv = 50.0\n')
    got = load_cases(listed)
    assert [(c.drive, c.experiment, dict(c.gains)) for c in got] == [("double", "rest", {}),
                                                                     ("single-b5", "rest", {"kv": 50.0})]


@pytest.mark.parametrize("text,match", [("[base\n", "not valid TOML"), ("[colour]\n", "unknown table"),
                                        ("[base]\nflavour = 1\n", "unknown case field")])
def test_bad_case_files_raise_clear_errors(tmp_path, text, match):
    p = tmp_path / "bad.toml"
    p.write_text(text)
    with pytest.raises(ValueError, match=match):
        load_cases(p)


def test_a_failing_case_is_a_row_and_the_others_still_run(plant_fmu, tmp_path):
    cases = [Case.from_dict(FAST), Case.from_dict({**FAST, "drive": "no-such-drive"}),
             Case.from_dict({**FAST, "gains": {"kq": 1.0}}), Case.from_dict({**FAST, "experiment": "dance"}),
             Case.from_dict({**FAST, "gains": {"kp": 400.0}})]
    table = run_sweep(cases, plant_fmu, LocalBackend(1), out=tmp_path)
    assert list(table["case"]) == [c.key for c in cases]
    status = list(table["status"])
    assert status[0] == "ok" and status[4] == "ok"
    assert "unknown drive 'no-such-drive'" in status[1]
    assert "unknown gain(s) kq" in status[2]
    assert "unknown experiment 'dance'" in status[3]
    assert table.loc[[0, 4], "m.overshoot_percent"].notna().all()
    assert (tmp_path / "sweep.csv").is_file()
    assert len(read_rows(tmp_path / "sweep.jsonl")) == 5


def test_reused_instance_gives_the_same_result_as_a_fresh_one(plant_fmu):
    """One FMU instance reused with fmi2Reset: A, B, A on it equals A on a fresh process's instance."""
    a, b = _cases()[0], _cases()[2]
    m = worker_master(str(plant_fmu))
    first, _, again = run_case(a, m), run_case(b, m), run_case(a, m)
    metrics = [k for k in first if k.startswith("m.")]
    assert metrics and all(first[k] == again[k] or (first[k] != first[k] and again[k] != again[k]) for k in metrics)
    assert first["dostep_s"] > 0 and first["runtime_s"] >= first["dostep_s"]


def test_interrupted_sweep_resumes_without_rerunning_finished_cases(plant_fmu, tmp_path):
    cases = _cases()
    run_sweep(cases[:2], plant_fmu, LocalBackend(1), out=tmp_path)
    jsonl = tmp_path / "sweep.jsonl"
    with open(jsonl, "a") as f:
        f.write('{"case": "torn-line')  # a sweep killed while writing
    before = {r["case"]: r for r in read_rows(jsonl)}
    seen = []
    table = run_sweep(cases, plant_fmu, LocalBackend(1), out=tmp_path, resume=True,
                      progress=lambda done, total, failed=0: seen.append((done, total, failed)))
    assert seen == [(1, 1, 0)]  # only the missing case ran ...
    assert [r["case"] for r in read_rows(jsonl)][len(before):] == [cases[2].key]  # ... and was appended
    assert list(table["case"]) == [c.key for c in cases]
    for k, row in before.items():
        assert table.set_index("case").loc[k, "runtime_s"] == row["runtime_s"]  # kept, not re-run


@pytest.mark.slow
def test_local_processes_and_a_dask_localcluster_give_exactly_the_same_table(plant_fmu, tmp_path):
    distributed = pytest.importorskip("distributed")
    cases = _cases() + [Case.from_dict({**FAST, "drive": "no-such-drive"})]
    serial = run_sweep(cases, plant_fmu, LocalBackend(1))
    pooled = run_sweep(cases, plant_fmu, LocalBackend(2))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cl, \
            distributed.Client(cl) as client:
        dask_table = run_sweep(cases, plant_fmu, DaskBackend(client), out=tmp_path)
        workers = set(dask_table["worker"])
    assert same_table(serial, pooled)
    assert same_table(serial, dask_table)
    assert len(workers) >= 1 and dask_table["status"].iloc[-1].startswith("error")
    # the parquet copy holds the same table
    pd = pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    assert same_table(dask_table, pd.read_parquet(tmp_path / "sweep.parquet"))
    assert json.loads((tmp_path / "sweep.jsonl").read_text().splitlines()[0])["case"] in set(dask_table["case"])


def test_a_rerun_without_resume_never_destroys_an_earlier_sweep(plant_fmu, tmp_path):
    cases = _cases()[:1]
    run_sweep(cases, plant_fmu, LocalBackend(1), out=tmp_path)
    before = (tmp_path / "sweep.jsonl").read_text()
    with pytest.raises(FileExistsError, match="--resume"):
        run_sweep(cases, plant_fmu, LocalBackend(1), out=tmp_path)
    assert (tmp_path / "sweep.jsonl").read_text() == before


def _strict_rows(path):
    """Rows of a sweep.jsonl read by a strict JSON parser: a bare NaN or Infinity raises."""
    def refuse(constant):
        raise ValueError(f"non-standard JSON constant {constant} in {path}")

    return [json.loads(line, parse_constant=refuse) for line in path.read_text().splitlines()]


class _RowsBackend:
    """A backend whose rows carry a NaN and an infinity, as a diverged case's metrics do (issue 21)."""

    jobs = 1

    def map(self, fn, payloads, fmu, designs=None):
        for p in payloads:
            yield {"case": Case.from_dict(p).key, "status": "ok", "m.spike_arcsec": float("nan"),
                   "m.rms_arcsec": float("inf"), "m.delay_s": 0.5}


def test_sweep_jsonl_rows_are_strict_json(plant_fmu, tmp_path):
    run_sweep([Case.from_dict(FAST)], plant_fmu, _RowsBackend(), out=tmp_path)
    rows = _strict_rows(tmp_path / "sweep.jsonl")
    assert rows[0]["m.spike_arcsec"] is None and rows[0]["m.rms_arcsec"] is None and rows[0]["m.delay_s"] == 0.5


def test_a_jammed_positioning_case_nulls_its_figures_and_keeps_them_raw(monkeypatch):
    """Issue 21: sweep rows mark cells that are not measurements, as the matrix does."""
    from harness.campaigns import runner

    def jammed_run(master, case):
        return {"lost_motion_arcsec": 2.0e6, runner._STATUS: "jammed"}

    monkeypatch.setattr(runner, "run_experiment", jammed_run)

    class Master:
        total_step_seconds = 0.0

    row = runner.run_case(Case.from_dict({**FAST, "experiment": "lost-motion"}), Master())
    assert row["status"] == "jammed"
    assert row["m.lost_motion_arcsec"] is None and row["raw.lost_motion_arcsec"] == 2.0e6
