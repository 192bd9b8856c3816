"""The native FMUs' win64 binaries, run under wine, and warning-free C (issue 19, section 4).

``python -m harness build`` cross-compiles each native FMU for ``binaries/win64`` when Debian's
mingw-w64 (``x86_64-w64-mingw32-gcc``) is installed.  Here a minimal C FMI host
(``minimal_fmi_host.c``: LoadLibrary/GetProcAddress, or dlopen on Linux) is compiled twice, with
gcc and with mingw; the mingw host runs the DLL under ``wine64`` and the gcc host the linux64
library.  Both must print the same bits at every step: the plant at 1 ms for 1 s with both motor
torques and a table load, the controller on moving plant angles.  The gcc host itself is checked
against fmpy on the linux64 binary, so the comparison does not rest on the test host alone.

Every native C source (generated headers included, as shipped in ``sources/``) compiles with
``-Wall -Wextra -Werror`` under gcc and under mingw.

Each test skips with one line when the tool it needs is absent (``.ci/run`` installs both when apt
is available).
"""
from __future__ import annotations

import math
import os
import shutil
import struct
import subprocess
import zipfile
from pathlib import Path

import pytest

from harness.cosim.native_build import CFLAGS, WIN64_CC, WIN64_CFLAGS, fmi_headers, win64_compiler

HERE = Path(__file__).resolve().parent
HOST = HERE / "minimal_fmi_host.c"
STEP = 1e-3
STEPS = 1000


def wine() -> str | None:
    """Debian's wine64 loader (``/usr/lib/wine/wine64``; not on PATH), or None."""
    return shutil.which("wine64") or next((p for p in ("/usr/lib/wine/wine64",) if os.access(p, os.X_OK)), None)


needs_mingw = pytest.mark.skipif(win64_compiler() is None, reason=f"{WIN64_CC} absent (apt-get install "
                                                                   "gcc-mingw-w64-x86-64)")
needs_wine = pytest.mark.skipif(wine() is None, reason="wine64 absent (apt-get install wine64)")


def hexbits(x: float) -> str:
    return struct.pack(">d", x).hex()


@pytest.fixture(scope="module")
def native_fmus(tmp_path_factory):
    from harness.cosim.native_build import build_native_controller
    from harness.cosim.native_plant import build_native_plant

    out = tmp_path_factory.mktemp("native-win64")
    win64 = win64_compiler() is not None
    return {"plant": build_native_plant(out, win64=win64), "controller": build_native_controller(out, win64=win64)}


@pytest.fixture(scope="module")
def hosts(tmp_path_factory):
    out = tmp_path_factory.mktemp("hosts")
    include = f"-I{fmi_headers()}"
    linux = out / "host"
    subprocess.run(["cc", "-O2", "-std=c99", "-Wall", "-Wextra", "-Werror", include, str(HOST), "-o", str(linux),
                    "-ldl"], check=True)
    found = {"linux64": [str(linux)]}
    if win64_compiler() and wine():
        exe = out / "host.exe"
        subprocess.run([win64_compiler(), "-O2", "-std=c99", "-Wall", "-Wextra", "-Werror",
                        "-D__USE_MINGW_ANSI_STDIO=1", "-static-libgcc", include, str(HOST), "-o", str(exe)],
                       check=True)
        found["win64"] = [wine(), str(exe)]
    return found


def scenario(fmu: Path, kind: str) -> tuple[list[tuple[int, str, float]], list[str]]:
    """(step k, input name, value) changes and the Real outputs to print."""
    from fmpy import read_model_description

    md = read_model_description(str(fmu))
    outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
    if kind == "plant":
        changes = [(0, "motorA.torque", 6.0), (0, "motorB.torque", 4.0), (STEPS // 4, "table.loadTorque", 400.0),
                   (STEPS // 2, "motorA.torque", -6.0), (STEPS // 2, "motorB.torque", -5.0),
                   (3 * STEPS // 4, "table.loadTorque", -150.0)]
    else:
        changes = [(k, name, scale * math.sin(0.05 * k + phase)) for k in range(STEPS)
                   for name, scale, phase in (("motorA.angle", 0.5, 0.0), ("motorB.angle", 0.5, 0.01),
                                              ("table.angle", 0.5 / 240.0, 0.02))]
    return changes, outputs


def run_host(command: list[str], fmu: Path, platform: str, tmp: Path, kind: str, binary: Path | None = None) -> list[str]:
    """The host's rows (hex bits of the Real outputs per step) for the FMU's binary, or for ``binary``."""
    from fmpy import read_model_description

    folder = tmp / f"{kind}-{platform}" / ("shipped" if binary is None else binary.stem)
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    changes, outputs = scenario(fmu, kind)
    schedule = folder / "schedule.txt"
    schedule.write_text("".join(f"{k} {vr[name]} {hexbits(value)}\n" for k, name, value in changes))
    ext = "dll" if platform == "win64" else "so"
    if binary is None:
        binary = folder / "binaries" / platform / f"{md.coSimulation.modelIdentifier}.{ext}"
    env = dict(os.environ)
    if platform == "win64":
        env.update(WINEPREFIX=str(tmp / "wineprefix"), WINEDEBUG="-all")
        binary_arg = "Z:" + str(binary).replace("/", "\\")
    else:
        binary_arg = str(binary)
    done = subprocess.run([*command, binary_arg, md.guid, str(STEPS), hexbits(STEP), str(schedule),
                           *(str(vr[n]) for n in outputs)], capture_output=True, text=True, env=env, timeout=600)
    assert done.returncode == 0, f"{platform} host: exit {done.returncode}: {done.stderr[-2000:]}"
    lines = [line.strip("\r") for line in done.stdout.replace("\r\n", "\n").split("\n") if line.strip("\r")]
    assert len(lines) == STEPS, f"{platform}: {len(lines)} rows"
    return lines


def fmpy_rows(fmu: Path, kind: str) -> list[str]:
    """The same scenario through fmpy's FMU2Slave on the linux64 binary, formatted as the host prints."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    changes, outputs = scenario(fmu, kind)
    slave = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(fmu)),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName="fmpy")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    rows, i = [], 0
    for k in range(STEPS):
        while i < len(changes) and changes[i][0] <= k:
            slave.setReal([vr[changes[i][1]]], [changes[i][2]])
            i += 1
        slave.doStep(currentCommunicationPoint=k * STEP, communicationStepSize=STEP)
        rows.append(" ".join(hexbits(y) for y in slave.getReal([vr[n] for n in outputs])))
    slave.terminate()
    slave.freeInstance()
    return rows


def test_build_ships_win64_beside_linux64_when_mingw_is_present(native_fmus):
    for fmu in native_fmus.values():
        with zipfile.ZipFile(fmu) as z:
            names = set(z.namelist())
            note = z.read("documentation/building.txt").decode()
        identifier = fmu.stem
        assert f"binaries/linux64/{identifier}.so" in names
        assert (f"binaries/win64/{identifier}.dll" in names) == (win64_compiler() is not None)
        assert "fmi2Functions.h" in note and "fmpy/c-code" in note and "-ffp-contract=off" in note


@needs_mingw
def test_the_win64_dll_needs_only_windows_system_libraries_and_exports_fmi2(native_fmus, tmp_path):
    objdump = shutil.which(WIN64_CC.replace("gcc", "objdump"))
    if objdump is None:
        pytest.skip("x86_64-w64-mingw32-objdump absent")
    for fmu in native_fmus.values():
        with zipfile.ZipFile(fmu) as z:
            dll = tmp_path / f"{fmu.stem}.dll"
            dll.write_bytes(z.read(f"binaries/win64/{fmu.stem}.dll"))
        dump = subprocess.run([objdump, "-p", str(dll)], capture_output=True, text=True, check=True).stdout
        imports = {line.split(":")[1].strip().lower() for line in dump.splitlines() if "DLL Name:" in line}
        assert imports <= {"kernel32.dll", "msvcrt.dll"}, imports
        table = dump[dump.index("[Ordinal/Name Pointer] Table"):].split("\n\n")[0].splitlines()[1:]
        exported = {line.split()[-1] for line in table if line.strip()}
        assert exported and all(name.startswith("fmi2") for name in exported), sorted(exported)[:5]
        assert "fmi2DoStep" in exported and "fmi2Instantiate" in exported


def rows_to_floats(rows: list[str]) -> list[list[float]]:
    return [[struct.unpack(">d", bytes.fromhex(h))[0] for h in row.split()] for row in rows]


def compile_with_portable_math(fmu: Path, platform: str, tmp: Path) -> Path:
    """The FMU's sources/ compiled as shipped, but with portable_math.h's sin, cos, tan, exp and pow."""
    sources = native_sources(fmu, tmp / f"pm-{platform}")
    if platform == "win64":
        cc, flags, out = win64_compiler(), list(WIN64_CFLAGS), sources.parent / f"{fmu.stem}.dll"
    else:
        cc, flags, out = os.environ.get("CC", "cc"), list(CFLAGS), sources.parent / f"{fmu.stem}.so"
    subprocess.run([cc, *flags, "-include", str(HERE / "portable_math.h"), f"-I{fmi_headers()}", f"-I{sources}",
                    *map(str, sorted(sources.glob("*.c"))), "-o", str(out), "-lm"], check=True)
    return out


@pytest.mark.parametrize("kind", ["plant", "controller"])
def test_the_test_host_on_linux64_steps_as_fmpy(kind, native_fmus, hosts, tmp_path):
    """The minimal host is a faithful FMI host: on the linux64 binary it prints fmpy's outputs, bit for bit."""
    fmu = native_fmus[kind]
    rows = run_host(hosts["linux64"], fmu, "linux64", tmp_path, kind)
    assert len(set(rows)) > STEPS // 2
    assert rows == fmpy_rows(fmu, kind)


@needs_mingw
@needs_wine
def test_win64_under_wine_equals_linux64_bit_for_bit_given_the_same_libm(native_fmus, hosts, tmp_path):
    """The plant, 1 s at 1 ms, both motor torques and a table load, with one math library on both."""
    fmu = native_fmus["plant"]
    linux = run_host(hosts["linux64"], fmu, "linux64", tmp_path, "plant",
                     compile_with_portable_math(fmu, "linux64", tmp_path))
    windows = run_host(hosts["win64"], fmu, "win64", tmp_path, "plant",
                       compile_with_portable_math(fmu, "win64", tmp_path))
    assert len(set(linux)) > STEPS // 2  # the outputs move
    assert windows == linux  # every output, every step, to the bit
    shipped = rows_to_floats(run_host(hosts["linux64"], fmu, "linux64", tmp_path, "plant"))
    portable = rows_to_floats(linux)
    # and the portable math is a faithful stand-in: the same motion (table.angle, measured 1.8e-6 of its swing)
    table = 0
    swing = max(r[table] for r in shipped) - min(r[table] for r in shipped)
    assert max(abs(a[table] - b[table]) for a, b in zip(shipped, portable)) < 1e-5 * swing


@needs_mingw
@needs_wine
def test_the_controller_win64_under_wine_equals_linux64_bit_for_bit(native_fmus, hosts, tmp_path):
    fmu = native_fmus["controller"]
    linux = run_host(hosts["linux64"], fmu, "linux64", tmp_path, "controller")
    windows = run_host(hosts["win64"], fmu, "win64", tmp_path, "controller")
    assert len(set(linux)) > STEPS // 2
    assert windows == linux


LIBM_PROBE = r'''
#include <inttypes.h>
#include <math.h>
#include <stdio.h>
#include <string.h>
static uint64_t bits(double d) { uint64_t u; memcpy(&u, &d, sizeof u); return u; }
int main(void) {
    uint64_t s = 88172645463325252u;
    int i;
    for (i = 0; i < 20000; ++i) {
        double x, y;
        s ^= s << 13; s ^= s >> 7; s ^= s << 17;
        x = ((double)(s >> 11) / 9007199254740992.0 - 0.5) * 200.0;
        y = (double)((s * 2654435761u) >> 11) / 9007199254740992.0 * 3.0;
        printf("%016" PRIx64 " %016" PRIx64 " %016" PRIx64 " %016" PRIx64 "\n",
               bits(sin(x)), bits(cos(x)), bits(pow(fabs(x), y)), bits(sqrt(fabs(x))));
    }
    return 0;
}
'''


@needs_mingw
@needs_wine
def test_the_shipped_plant_dll_follows_linux64_to_the_c_runtimes_rounding(native_fmus, hosts, tmp_path):
    """With the C runtime's own libm the trajectories part at the first differently rounded sin, cos or pow.

    msvcrt (here wine's) and glibc round some sin, cos and pow results differently in the last bit
    (measured below); the plant's stiff meshes then carry that difference on.  Until then the two
    are identical, and the table angle stays within 1e-6 of its swing (measured: 3e-8).
    """
    probe = tmp_path / "libm_probe.c"
    probe.write_text(LIBM_PROBE)
    subprocess.run(["cc", "-O2", str(probe), "-o", str(tmp_path / "probe"), "-lm"], check=True)
    subprocess.run([win64_compiler(), "-O2", "-D__USE_MINGW_ANSI_STDIO=1", str(probe), "-o",
                    str(tmp_path / "probe.exe")], check=True)
    glibc = subprocess.run([str(tmp_path / "probe")], capture_output=True, text=True, check=True).stdout.split()
    env = {**os.environ, "WINEPREFIX": str(tmp_path / "wineprefix"), "WINEDEBUG": "-all"}
    crt = subprocess.run([wine(), str(tmp_path / "probe.exe")], capture_output=True, text=True, env=env,
                         check=True).stdout.split()
    differ = {name: sum(a != b for a, b in zip(glibc[j::4], crt[j::4]))
              for j, name in enumerate(("sin", "cos", "pow", "sqrt"))}
    assert differ["sqrt"] == 0  # correctly rounded by IEEE 754 on both: the probe compares like with like
    assert differ["sin"] + differ["cos"] + differ["pow"] > 0, differ

    fmu = native_fmus["plant"]
    linux = run_host(hosts["linux64"], fmu, "linux64", tmp_path, "plant")
    windows = run_host(hosts["win64"], fmu, "win64", tmp_path, "plant")
    first = next((k for k, (a, b) in enumerate(zip(linux, windows)) if a != b), None)
    assert first is None or first > 0
    a, b = rows_to_floats(linux), rows_to_floats(windows)
    swing = max(r[0] for r in a) - min(r[0] for r in a)
    assert max(abs(x[0] - y[0]) for x, y in zip(a, b)) < 1e-6 * swing


def native_sources(fmu: Path, tmp: Path) -> Path:
    folder = tmp / fmu.stem
    with zipfile.ZipFile(fmu) as z:
        for name in z.namelist():
            if name.startswith("sources/"):
                z.extract(name, folder)
    return folder / "sources"


@pytest.mark.parametrize("compiler", ["gcc", "mingw"])
def test_native_sources_compile_with_all_warnings_as_errors(compiler, native_fmus, tmp_path):
    cc = shutil.which(os.environ.get("CC", "cc")) if compiler == "gcc" else win64_compiler()
    if cc is None:
        pytest.skip(f"{'cc' if compiler == 'gcc' else WIN64_CC} absent")
    for fmu in native_fmus.values():
        sources = native_sources(fmu, tmp_path / compiler)
        out = tmp_path / compiler / (fmu.stem + (".dll" if compiler == "mingw" else ".so"))
        flags = ["-fPIC", "-fvisibility=hidden"] if compiler == "gcc" else ["-DDRIVE_API="]
        done = subprocess.run([cc, "-O2", "-shared", "-std=c99", "-ffp-contract=off", "-Wall", "-Wextra", "-Werror",
                               *flags, f"-I{fmi_headers()}", f"-I{sources}", *map(str, sorted(sources.glob("*.c"))),
                               "-o", str(out), "-lm"], capture_output=True, text=True)
        assert done.returncode == 0, f"{compiler}, {fmu.stem}:\n{done.stderr}"


def test_without_mingw_the_build_says_so_in_one_line_and_ships_linux64_only(tmp_path, monkeypatch, capsys):
    from harness.cosim import native_build, native_plant

    monkeypatch.setattr(native_build, "win64_compiler", lambda: None)
    monkeypatch.setattr(native_plant, "win64_compiler", lambda: None)
    paths = native_plant.build_native_all(tmp_path)
    notes = [line for line in capsys.readouterr().err.splitlines() if WIN64_CC in line]
    assert len(notes) == 1 and "linux64 only" in notes[0]
    for fmu in paths[:2]:
        with zipfile.ZipFile(fmu) as z:
            platforms = {n.split("/")[1] for n in z.namelist() if n.startswith("binaries/")}
            assert platforms == {"linux64"}
            assert "ships binaries for: linux64." in z.read("documentation/building.txt").decode()
