"""Ctrl-C during a sweep or a comparison: one line on stderr, exit code 130, the finished rows saved."""
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from harness.campaigns.tables import read_rows
from harness.cli import main

CASES = '''
[base]
drive = "single-b0"
loop = "semi"
controller = "pid"
experiment = "step"
[base.options]
duration = 1.0
[grid]
"gains.kp" = [100.0, 150.0, 200.0, 250.0, 300.0, 350.0, 400.0, 450.0]
'''
#: Progress lines: what the interrupted command printed on stderr besides its one message.
PROGRESS = ("sweep: ", "compare: ", "designing gains for ")


def _start(argv):
    """The CLI in its own process group, as a terminal runs it (Ctrl-C reaches every process in it)."""
    return subprocess.Popen([sys.executable, "-m", "harness", *argv], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)


def _wait_for(condition, proc, timeout=120.0):
    t0 = time.monotonic()
    while not condition():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() - t0 < timeout, "the first row never came"
        time.sleep(0.05)


def _interrupt(proc) -> tuple[list[str], str]:
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    return [line for line in err.splitlines() if not line.startswith(PROGRESS)], err


@pytest.mark.slow
@pytest.mark.parametrize("jobs", ["1", "2"])
def test_ctrl_c_during_a_sweep_saves_the_finished_rows_and_resume_runs_only_the_rest(plant_fmu, tmp_path, jobs):
    cases = tmp_path / "cases.toml"
    cases.write_text(CASES)
    out = tmp_path / "out"
    jsonl = out / "sweep.jsonl"
    argv = ["sweep", str(cases), "--fmu", str(plant_fmu), "--out", str(out), "--jobs", jobs]
    proc = _start(argv)
    _wait_for(lambda: jsonl.is_file() and jsonl.read_text().count("\n") >= 1, proc)
    lines, err = _interrupt(proc)
    assert proc.returncode == 130
    assert len(lines) == 1, err
    assert "interrupted after" in lines[0] and "--resume" in lines[0] and "Traceback" not in err
    assert "designing gains for single-b0/semi" in err  # the design showed progress too
    finished = read_rows(jsonl)
    table = pd.read_csv(out / "sweep.csv")  # the partial table: exactly the rows that finished
    # with 2 workers the rows finish out of case order: the table holds the same cases
    assert 1 <= len(table) < 8 and sorted(table["case"]) == sorted(r["case"] for r in finished)
    assert (table["status"] == "ok").all()  # Ctrl-C never turns the running case into an error row
    assert main(argv + ["--resume"]) == 0
    rows = read_rows(jsonl)
    assert len(rows) == 8 and len({r["case"] for r in rows}) == 8  # only the rest ran
    assert len(pd.read_csv(out / "sweep.csv")) == 8


@pytest.mark.slow
def test_ctrl_c_during_compare_writes_the_finished_cells(plant_fmu, tmp_path):
    out = tmp_path / "compare"
    proc = _start(["compare", "--short", "--drives", "single-b0,single-b5", "--loops", "semi", "--jobs", "1",
                   "--fmu", str(plant_fmu), "--out", str(out)])
    seen = []

    def first_cell():
        seen.append(proc.stderr.readline())
        return seen[-1].startswith("compare: 1/2")

    _wait_for(first_cell, proc)
    lines, err = _interrupt(proc)
    assert proc.returncode == 130
    assert len(lines) == 1 and "interrupted after 1 of 2 cells" in lines[0], seen + [err]
    payload = json.loads((out / "compare.json").read_text())
    assert payload["interrupted"] is True and [r["drive"] for r in payload["rows"]] == ["single-b0"]
    assert "Interrupted" in (out / "compare.md").read_text()


# --- issue 21: a double Ctrl-C and a SIGKILL of the command with --jobs 2 -----------------------------------

def _started_sweep(plant_fmu, tmp_path):
    cases = tmp_path / "cases.toml"
    cases.write_text(CASES)
    out = tmp_path / "out"
    proc = _start(["sweep", str(cases), "--fmu", str(plant_fmu), "--out", str(out), "--jobs", "2"])
    _wait_for(lambda: (out / "sweep.jsonl").is_file() and (out / "sweep.jsonl").read_text().count("\n") >= 1, proc)
    return proc, out


@pytest.mark.slow
def test_a_double_ctrl_c_with_two_workers_still_exits_130_with_one_line(plant_fmu, tmp_path):
    """The second Ctrl-C, while the first one stops the pool, killed the command by the signal (exit -2)."""
    proc, out = _started_sweep(plant_fmu, tmp_path)
    os.killpg(proc.pid, signal.SIGINT)
    time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    lines = [line for line in err.splitlines() if not line.startswith(PROGRESS)]
    assert proc.returncode == 130, err
    assert len(lines) == 1 and "interrupted after" in lines[0] and "Traceback" not in err, err
    assert (out / "sweep.csv").is_file()


def _children(pid: int) -> list[int]:
    found = []
    for entry in os.listdir("/proc"):
        if entry.isdigit():
            try:
                with open(f"/proc/{entry}/stat") as fh:
                    fields = fh.read().rsplit(")", 1)[1].split()
            except OSError:
                continue
            if int(fields[1]) == pid:
                found.append(int(entry))
    return found


def _semaphores() -> list[str]:
    """Named POSIX semaphores of multiprocessing (sem.mp-*) in /dev/shm."""
    shm = Path("/dev/shm")
    return [p.name for p in shm.glob("sem.mp-*")] if shm.is_dir() else []


@pytest.mark.slow
@pytest.mark.skipif(not os.path.isdir("/proc"), reason="reads the process table from /proc")
def test_a_sigkill_of_the_command_leaves_no_worker_and_no_traceback(plant_fmu, tmp_path):
    """Workers of a killed command printed a BrokenPipeError traceback each; they now leave quietly at once.

    The resource tracker unlinks the pool's semaphores and says nothing of them."""
    semaphores = set(_semaphores())
    proc, _out = _started_sweep(plant_fmu, tmp_path)
    workers = _children(proc.pid)
    assert workers, "the sweep has no worker processes"
    os.kill(proc.pid, signal.SIGKILL)
    _, err = proc.communicate(timeout=60)
    t0 = time.monotonic()
    while any(os.path.exists(f"/proc/{w}") and open(f"/proc/{w}/stat").read().rsplit(")", 1)[1].split()[0] != "Z"
              for w in workers) and time.monotonic() - t0 < 30:
        time.sleep(0.2)
    alive = [w for w in workers if os.path.exists(f"/proc/{w}")
             and open(f"/proc/{w}/stat").read().rsplit(")", 1)[1].split()[0] != "Z"]
    assert not alive, f"workers {alive} outlived the killed command"
    assert "Traceback" not in err and "BrokenPipeError" not in err, err
    assert "leaked semaphore" not in err, err
    t0 = time.monotonic()
    while set(_semaphores()) - semaphores and time.monotonic() - t0 < 30:
        time.sleep(0.2)
    assert not set(_semaphores()) - semaphores, "the killed command left semaphores in /dev/shm"


def test_an_interrupt_waits_while_the_compiled_loop_runs_the_plant_fmu():
    """The compiled servo loop calls the (possibly pythonfmu) plant from C, so no fmpy frame is on the
    stack: the handler must still see that an FMU call is under way and hold the interrupt."""
    from harness import cli
    from harness.servo import compiled_servo

    frame = sys._getframe()
    assert not cli._inside_fmu_call(frame)
    compiled_servo._IN_FMU_CALLS[0] += 1
    try:
        assert cli._inside_fmu_call(frame)
    finally:
        compiled_servo._IN_FMU_CALLS[0] -= 1
    assert not cli._inside_fmu_call(frame)
