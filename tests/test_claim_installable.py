"""The project installs as a wheel and works from any directory, without the checkout on the path.

A wheel is built from the checkout and installed into a fresh virtual
environment whose only other path entry is this interpreter's
site-packages (for the dependencies; its ``.pth`` files are not run, so no
editable install of the checkout leaks in).  From a temporary directory the
console script answers ``--help``, ``python -m harness build`` builds the
FMUs, and a short closed-loop experiment runs on the FMU it built.
"""
import json
import os
import subprocess
import sys
import sysconfig
import venv
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _run(cmd, cwd, timeout=600):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    done = subprocess.run([str(c) for c in cmd], cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert done.returncode == 0, f"{cmd} failed ({done.returncode}):\n{done.stdout}\n{done.stderr}"
    return done


@pytest.mark.slow
def test_wheel_installs_and_runs_outside_the_checkout(tmp_path):
    wheels = tmp_path / "wheels"
    _run([sys.executable, "-m", "pip", "wheel", "--no-deps", "-w", wheels, ROOT], tmp_path)
    wheel = next(wheels.glob("double_worm_drive-*.whl"))
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=False).create(env_dir)
    python = env_dir / "bin" / "python"
    own_site = Path(_run([python, "-c", "import sysconfig; print(sysconfig.get_paths()['purelib'])"],
                         tmp_path).stdout.strip())
    (own_site / "dependencies.pth").write_text(sysconfig.get_paths()["purelib"] + "\n")
    _run([sys.executable, "-m", "pip", "--python", python, "install", "--no-deps", "--no-index", "--ignore-installed",
          wheel], tmp_path)  # the dependencies path may hold an installed copy of the project: install over it

    work = tmp_path / "elsewhere"
    work.mkdir()
    where = _run([python, "-c", "import harness, double_worm_drive; print(harness.__file__); "
                  "print(double_worm_drive.__file__)"], work).stdout.split()
    assert all(Path(p).is_relative_to(env_dir) for p in where), where

    script = env_dir / "bin" / "double-worm-drive"
    assert "reversal" in _run([script, "--help"], work).stdout
    _run([python, "-m", "harness", "build", "--out", work / "fmus"], work)
    for name in ("DoubleWormDrive.fmu", "PositionController.fmu", "RotaryTableLoop.ssp"):
        assert (work / "fmus" / name).is_file()
    _run([script, "reversal", "--fmu", work / "fmus" / "DoubleWormDrive.fmu", "--drive", "single-b0",
          "--cycles", "2", "--amplitude", "0.05", "--out", work / "rev"], work)
    result = json.loads((work / "rev" / "reversal.json").read_text())
    assert result["drive"] == "single-b0" and result["reversal_rms_arcsec"] >= 0.0
