"""The on-disk cache of the industrial design (harness.servo.design_cache).

* A cache hit returns what the python-control design returned when it was computed: the same
  settings, margins and counts, bit for bit (floats by their repr digits), with their types.
* A corrupt, truncated or foreign file is ignored: the design is computed afresh and the file
  rewritten; a disabled cache never touches the disk.
* The key moves with every input of the design and with the design's sources.
* The industrial servo's configuration does not import python-control when the design is cached
  (its import costs seconds in every command-line process).
"""
from __future__ import annotations

import dataclasses
import json
import os
import math
import subprocess
import sys

import pytest
from double_worm_drive.control.industrial import ServoSettings

from harness.servo import design_cache, industrial_design
from harness.servo.defaults import SERVO_CLOCK
from harness.servo.drives import drive_plant


def same(a, b) -> bool:
    """Equal values of equal types, NaN equal to NaN, recursing through dicts and the settings."""
    if type(a) is not type(b):
        return False
    if isinstance(a, dict):
        return a.keys() == b.keys() and all(same(a[k], b[k]) for k in a)
    if dataclasses.is_dataclass(a):
        return all(same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a))
    if isinstance(a, float) and math.isnan(a):
        return math.isnan(b)
    if isinstance(a, float):
        return a == b and math.copysign(1.0, a) == math.copysign(1.0, b)
    return a == b


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv(design_cache.ENVIRONMENT, str(tmp_path / "cache"))
    return tmp_path / "cache"


def _small_result(kv: float = 42.0) -> dict:
    """A design result's shape (what :func:`industrial_design.design` returns), without the seconds of scanning."""
    margins = {"gain_margin_dB": math.inf, "phase_margin_deg": math.nan, "crossover_rad_s": 1234.5678901234567}
    return {"settings": ServoSettings(kv=kv, speed_kp=0.1 + 0.2), "speed_margins": {"stuck": dict(margins),
            "sliding": dict(margins)}, "speed_bandwidth_rad_s": -0.0, "position_margins": {"stuck": dict(margins)},
            "relative_margins": None, "symmetrisation_time_s": 1e-300, "designs_evaluated": 7}


def test_a_hit_returns_the_fresh_design_bit_for_bit(cache, monkeypatch):
    plant = drive_plant("double")
    fresh = design_cache.cached_design(plant, "semi", servo_clock=SERVO_CLOCK, torque_limit=20.0)  # miss: computed
    assert len(list(cache.glob("industrial-*.json"))) == 1

    def no_design(*args, **kwargs):
        raise AssertionError("a cache hit must not design")

    monkeypatch.setattr(industrial_design, "design", no_design)
    hit = design_cache.cached_design(plant, "semi", servo_clock=SERVO_CLOCK, torque_limit=20.0)
    assert hit is not fresh
    assert same(hit, fresh)
    assert hit["settings"] == fresh["settings"]
    assert same(design_cache.summary(hit), design_cache.summary(fresh))  # the JSON report too


def test_the_json_form_round_trips_exactly():
    result = _small_result()
    back = design_cache.decode(json.loads(json.dumps(design_cache.encode(result), allow_nan=False)))
    assert same(back, result)
    assert back["settings"].speed_kp == 0.1 + 0.2  # 0.30000000000000004, not 0.3


@pytest.mark.parametrize("damage", ["", "{", "not json", '{"key": "other", "result": {}}', '{"key": "KEY"}',
                                    '{"key": "KEY", "result": {"__dict__": [["settings", {"__int__": 1}]]}}',
                                    '{"key": "KEY", "result": {"__nonsense__": 1}}', "[]"])
def test_a_corrupt_or_foreign_file_is_ignored_and_rewritten(cache, monkeypatch, damage):
    calls = []

    def counted(params, loop, **options):
        calls.append((loop, options))
        return _small_result()

    monkeypatch.setattr(industrial_design, "design", counted)
    plant = {"worm.ratio": 40}
    name = design_cache.key(plant, "semi", torque_limit=20.0)
    path = design_cache.path_for(name)
    path.parent.mkdir(parents=True)
    path.write_text(damage.replace("KEY", name))
    assert design_cache.load(name) is None
    result = design_cache.cached_design(plant, "semi", torque_limit=20.0)
    assert calls == [("semi", {"torque_limit": 20.0})]
    assert same(result, _small_result())
    assert same(design_cache.load(name), _small_result())  # the file was replaced by a good one
    assert [p.name for p in cache.iterdir()] == [path.name]  # no temporary file left behind


def test_disabled_cache_designs_every_time_and_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.setenv(design_cache.ENVIRONMENT, "off")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    calls = []
    monkeypatch.setattr(industrial_design, "design", lambda *a, **k: calls.append(1) or _small_result())
    for _ in range(2):
        design_cache.cached_design({"worm.ratio": 40}, "semi")
    assert len(calls) == 2
    assert design_cache.folder() is None and list(tmp_path.iterdir()) == []


def test_default_folder_follows_xdg_cache_home(tmp_path, monkeypatch):
    monkeypatch.delenv(design_cache.ENVIRONMENT, raising=False)
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert design_cache.folder() == tmp_path / "double-worm-drive"


def test_the_key_moves_with_every_input_and_the_sources(monkeypatch):
    plant = {"worm.ratio": 40, "mesh.backlash": 1e-5}
    options = {"servo_clock": 125e-6, "torque_limit": 20.0}
    base = design_cache.key(plant, "semi", **options)
    others = [design_cache.key({**plant, "worm.ratio": 41}, "semi", **options),
              design_cache.key({**plant, "mesh.backlash": 2e-5}, "semi", **options),
              design_cache.key({**plant, "worm.ratio": 40.0}, "semi", **options),
              design_cache.key(plant, "full", **options),
              design_cache.key(plant, "semi", **{**options, "servo_clock": 250e-6}),
              design_cache.key(plant, "semi", **{**options, "torque_limit": 10.0}),
              design_cache.key(plant, "semi", servo_clock=125e-6)]
    assert len({base, *others}) == 1 + len(others)
    # the order of the items and options does not matter
    assert base == design_cache.key(dict(reversed(list(plant.items()))), "semi", torque_limit=20.0, servo_clock=125e-6)
    monkeypatch.setattr(design_cache, "_source_digest", lambda: "edited")
    assert design_cache.key(plant, "semi", **options) != base
    monkeypatch.undo()
    monkeypatch.setattr(design_cache, "_versions", lambda: {"control": "0.0"})
    assert design_cache.key(plant, "semi", **options) != base


def test_the_industrial_configuration_from_the_cache_needs_no_python_control(cache):
    code = ("import sys\n"
            "from harness.servo.drives import make_config\n"
            "assert 'control' not in sys.modules, 'import'\n"
            "config = make_config('double', 'semi')\n"
            "print('control' in sys.modules, repr(config.servo.kv))\n")
    env_run = dict(os.environ)
    first = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env_run, check=True)
    second = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env_run, check=True)
    assert first.stdout.split()[0] == "True"  # the miss designs with python-control
    assert second.stdout.split() == ["False", first.stdout.split()[1]]  # the hit does not, and agrees


def test_only_a_computed_design_is_announced(cache, monkeypatch):
    monkeypatch.setattr(industrial_design, "design", lambda *a, **k: _small_result())
    notices = []
    for _ in range(2):
        design_cache.cached_design({"worm.ratio": 40}, "semi", announce=lambda: notices.append("designing"))
    assert notices == ["designing"]  # the second call is a hit
