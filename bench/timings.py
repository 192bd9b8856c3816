"""The one timing run: every figure of the README's "Timings" table, with the machine's load and a reference workload.

Not a test; numbers vary by machine.  One command measures, in this order:

1. a **reference workload** (pure Python, standard library only, one core:
   :data:`REFERENCE_CALLS` calls of ``math.sin`` summed, best of 3), so that a
   reader can scale every figure to another machine: time there ~ time here x
   (reference there / reference here), on an equally loaded machine;
2. the **jobs** as a user runs them, each a whole process (start-up included)
   writing to a temporary folder: ``build`` first (its FMUs serve the other
   jobs), then the demo and each experiment with its CLI defaults, the full
   comparison matrix, the worked tuning example of docs/tuning.md, the paper
   study, the test suite of the README's second command, and a build and a
   ``reversal`` without a C compiler (the Python kernel's cost in a job);
3. the **micro-benchmarks** (``bench_kernel.py``, ``bench_plant.py``,
   ``bench_native.py``, ``bench_sweep.py``), whose printed tables are kept
   word for word.

The load average (/proc/loadavg, 1 minute) is sampled every 2 s during the
whole run.  The Markdown table is printed and written with the JSON record and
each job's output to ``--out`` (default ``results/timings/``).

Usage: python bench/timings.py [--out DIR] [--skip NAME,...] [--only NAME,...]
(names: ``python bench/timings.py --list``); ``--render DIR/timings.json`` prints
the table of an earlier run again.
"""
from __future__ import annotations

import argparse
import json
import math
import os
import platform
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
#: Calls of math.sin in the reference workload (about 0.3 s on a 2020s x86-64 core).
REFERENCE_CALLS = 2_000_000
#: The worked tuning example (README "Tuning", docs/tuning.md): frictionless table, mu_s = mu in the worms.
TUNE_EXAMPLE = ["tune", "--map", "--jobs", "2", "--param", "table.coulombTorque=0", "--param",
                "table.staticTorque=0", "--param", "worm.staticFrictionCoefficient=0.06"]
#: name -> (what it is, the command after ``python``); ``{fmu}`` and ``{out}`` are filled in per run.
JOBS = {
    "build": ("both sets of FMUs and the SSP", ["-m", "harness", "build", "--out", "{out}"]),
    "demo": ("load-reversal table and the short matrix (12 cells, industrial servo)", ["-m", "harness", "demo", "--fmu", "{fmu}", "--out", "{out}"]),
    "reversal": ("3 sine cycles, 6 s simulated", ["-m", "harness", "reversal", "--fmu", "{fmu}", "--out", "{out}"]),
    "lost-motion": ("3 positions x 3 repeats x 2 sides", ["-m", "harness", "lost-motion", "--fmu", "{fmu}", "--out", "{out}"]),
    "iso230": ("9 targets x 5 runs x 2 directions, 142 s simulated at the 125 us servo clock", ["-m", "harness", "iso230", "--fmu", "{fmu}", "--out", "{out}"]),
    "preload": ("7 preloads", ["-m", "harness", "preload", "--fmu", "{fmu}", "--out", "{out}"]),
    "compare": ("the full matrix", ["-m", "harness", "compare", "--jobs", "2", "--fmu", "{fmu}", "--out", "{out}"]),
    "tune": ("the worked example of docs/tuning.md", ["-m", "harness", *TUNE_EXAMPLE, "--fmu", "{fmu}", "--out", "{out}"]),
    "paper-reduced": ("coarse grids", ["-m", "harness", "paper", "--reduced", "--out", "{out}"]),
    "paper": ("the full study", ["-m", "harness", "paper", "--out", "{out}"]),
    "suite": ("the test suite on 2 workers", ["-m", "pytest", "-q", "-n", "2", "--dist", "loadfile", "-p", "no:cacheprovider"]),
    "build-without-cc": ("no C compiler (`CC` names none): the pythonfmu FMUs, Python kernel; exit 2 at the native ones",
                         ["-m", "harness", "build", "--out", "{out}"], {"CC": "/nonexistent/cc"}),
    "reversal-python-kernel": ("`reversal` on that FMU (the Python kernel)",
                               ["-m", "harness", "reversal", "--fmu", "{nocc_fmu}", "--out", "{out}"]),
}
#: Jobs that need another job's output first.
NEEDS = {"reversal-python-kernel": "build-without-cc"}
#: What the table shows of a job's own ``--out`` / ``--fmu`` (others are left out: they are the run's temp folders).
SHOWN_OPTIONS = {"build-without-cc": " --out nocc", "reversal-python-kernel": " --fmu nocc/DoubleWormDrive.fmu"}
#: name -> the micro-benchmark's command after ``python`` (run from the repository root).
BENCHES = {
    "kernel": ["bench/bench_kernel.py"],
    "servo": ["bench/bench_servo.py", "--fmu", "{native_fmu}"],
    "plant": ["bench/bench_plant.py", "--fmu", "{pythonfmu_fmu}"],  # compiled against Python kernel: the pythonfmu FMU
    "native": ["bench/bench_native.py"],
    "sweep": ["bench/bench_sweep.py", "--fmu", "{fmu}"],
}


def reference_workload(calls: int = REFERENCE_CALLS, repeats: int = 3) -> float:
    """Best wall time [s] of summing ``math.sin`` over ``calls`` arguments in pure Python."""
    best = math.inf
    for _ in range(repeats):
        t0 = time.perf_counter()
        total = 0.0
        for i in range(calls):
            total += math.sin(i * 1e-3)
        best = min(best, time.perf_counter() - t0)
    return best


class LoadSampler:
    """The 1-minute load average, sampled every ``period`` s on a thread while the run lasts."""

    def __init__(self, period: float = 2.0):
        self.period, self.samples = period, []
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def _run(self):
        while not self._stop.is_set():
            self.samples.append(os.getloadavg()[0])
            self._stop.wait(self.period)

    def __enter__(self):
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()

    def summary(self) -> dict:
        s = self.samples or [os.getloadavg()[0]]
        return {"min": min(s), "mean": sum(s) / len(s), "max": max(s), "samples": len(s)}


def machine() -> dict:
    """CPU model and count, Python and platform."""
    model = platform.processor() or ""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                model = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    return {"cpu": model, "cpus": os.cpu_count(), "python": platform.python_version(),
            "platform": platform.platform()}


def _fill(args: list[str], **values) -> list[str]:
    return [a.format(**values) for a in args]


def shown(command: list[str]) -> str:
    """The command as a user types it: ``python``, without the run's own ``--fmu``, ``--out`` and ``-p`` options."""
    words, skip = ["python"], False
    for word in command:
        if skip:
            skip = False
        elif word in ("--fmu", "--out", "-p"):
            skip = True
        else:
            words.append(word)
    return " ".join(words)


def run(command: list[str], log: Path, env: dict | None = None) -> tuple[float, int]:
    """Wall time [s] and exit code of ``python <command>`` from the repository root; output to ``log``."""
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, *command], cwd=ROOT, capture_output=True, text=True,
                          env={**os.environ, **(env or {})})
    wall = time.perf_counter() - t0
    log.write_text(f"$ python {' '.join(command)}\n{done.stdout}\n{done.stderr}")
    return wall, done.returncode


def duration(seconds: float) -> str:
    """``9.8 s`` below a minute, ``2 min 51 s`` above."""
    if seconds < 60:
        return f"{seconds:.1f} s"
    minutes, rest = divmod(round(seconds), 60)
    return f"{minutes} min {rest:02d} s"


def markdown(record: dict) -> str:
    """The README's table of one run, with the load, the machine and the reference workload."""
    m, load, ref = record["machine"], record["load"], record["reference_s"]
    lines = ["| job | what | wall time |", "|---|---|---|"]
    for job in record["jobs"]:
        wall = duration(job["wall_s"]) + ("" if job["returncode"] in (0, 1) else f" (exit {job['returncode']})")
        lines.append(f"| `{job['command']}` | {job['what']} | {wall} |")
    lines += ["", f"Machine: {m['cpus']} CPUs ({m['cpu'] or 'unknown CPU'}), Python {m['python']}; load average "
              f"{load['min']:.1f}–{load['max']:.1f} (mean {load['mean']:.1f}) during the run. Reference workload "
              f"({REFERENCE_CALLS:,} `math.sin` calls summed in pure Python, best of 3): {ref:.3f} s. "
              "Time on another machine ≈ time here × (its reference / this one)."]
    for name, bench in record["benches"].items():
        lines += ["", f"`{bench['command']}` ({duration(bench['wall_s'])}):", "", "```",
                  bench["output"].rstrip(), "```"]
    return "\n".join(lines)


def main(argv=None) -> int:
    names = list(JOBS) + list(BENCHES)
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("results/timings"), help="folder of timings.json/.md")
    parser.add_argument("--skip", default="", help="comma-separated names to leave out")
    parser.add_argument("--only", default="", help="comma-separated names to run (build always runs)")
    parser.add_argument("--list", action="store_true", help="list the names and exit")
    parser.add_argument("--render", type=Path, default=None, help="print the table of a timings.json and exit")
    args = parser.parse_args(argv)
    if args.render is not None:
        print(markdown(json.loads(args.render.read_text())))
        return 0
    if args.list:
        print("\n".join(f"{n}: {JOBS[n][0]}" if n in JOBS else f"{n}: python {' '.join(BENCHES[n])}" for n in names))
        return 0
    chosen = [n for n in args.only.split(",") if n] or names
    skip = {n for n in args.skip.split(",") if n}
    unknown = sorted((set(chosen) | skip) - set(names))
    if unknown:
        parser.error(f"unknown names {', '.join(unknown)}; choose from {', '.join(names)}")
    chosen = [n for n in names if n in chosen and n not in skip and n != "build"]
    chosen = [n for n in names if n in chosen or n in {NEEDS.get(c) for c in chosen}]
    args.out.mkdir(parents=True, exist_ok=True)
    record = {"machine": machine(), "jobs": [], "benches": {}}
    with tempfile.TemporaryDirectory(prefix="timings-") as tmp, LoadSampler() as sampler:
        tmp = Path(tmp)
        record["reference_s"] = reference_workload()
        for name in ["build", *chosen]:
            what, template, *env = JOBS[name] if name in JOBS else (None, BENCHES[name])
            out = tmp / name
            # the jobs run the native plant, the CLI's default; the pythonfmu one is the Python-kernel row's
            command = _fill(template, fmu=str(tmp / "build" / "native" / "DoubleWormDrive.fmu"), out=str(out),
                            native_fmu=str(tmp / "build" / "native" / "DoubleWormDrive.fmu"),
                            pythonfmu_fmu=str(tmp / "build" / "DoubleWormDrive.fmu"),
                            nocc_fmu=str(tmp / "build-without-cc" / "DoubleWormDrive.fmu"))
            wall, code = run(command, args.out / f"{name}.log", *env)
            print(f"{name}: {duration(wall)} (exit {code})", file=sys.stderr, flush=True)
            if name in JOBS:
                record["jobs"].append({"name": name, "what": what, "wall_s": wall, "returncode": code,
                                       "command": " ".join(f"{k}={v}" for k, v in (env[0] if env else {}).items())
                                                  + (" " if env else "") + shown(command)
                                                  + SHOWN_OPTIONS.get(name, "")})
            else:
                record["benches"][name] = {"command": shown(command), "wall_s": wall, "returncode": code,
                                           "output": (args.out / f"{name}.log").read_text().split("\n", 1)[1]}
    record["load"] = sampler.summary()
    text = markdown(record)
    (args.out / "timings.json").write_text(json.dumps(record, indent=2))
    (args.out / "timings.md").write_text(text + "\n")
    print(text)
    expected = {"build-without-cc": 2}  # it stops at the native FMUs, as it should without a compiler
    return 0 if all(j["returncode"] in (0, 1, expected.get(j["name"], 1)) for j in record["jobs"]) else 1


if __name__ == "__main__":
    raise SystemExit(main())
