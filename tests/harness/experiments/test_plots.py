"""The experiment figures show what the metrics computed (harness/experiments/plots.py; Agg backend, no FMU).

Each figure builder returns its matplotlib Figure; the tests read the
annotations, texts, scales and artists off it and compare them with the
result dicts the figures are drawn from.
"""
import math
from itertools import pairwise

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402
import pytest  # noqa: E402

from harness.experiments import plots  # noqa: E402
from harness.metrics.iso230 import evaluate  # noqa: E402
from harness.metrics.tracking import reversal_metrics  # noqa: E402

MINUS = "\u2212"


@pytest.fixture(autouse=True)
def close_figures():
    yield
    plt.close("all")


def _number(text: str) -> float:
    """The first number of a figure text (true minus sign and arcsec sign allowed)."""
    return float(text.split()[0].replace(MINUS, "-").replace(plots.ARCSEC, ""))


def _texts(fig, gid: str) -> list:
    return [t for ax in fig.axes for t in ax.texts if t.get_gid() == gid]


def _labels_have_units(fig, skip_y=()) -> None:
    """Every non-empty axis label names a unit in brackets, and the figure has at least one x label."""
    xlabels = [ax.get_xlabel() for ax in fig.axes if ax.get_xlabel()]
    assert xlabels
    for ax in fig.axes:
        for label in (ax.get_xlabel(), "" if ax in skip_y else ax.get_ylabel()):
            assert not label or ("[" in label and "]" in label), label


# --- reversal --------------------------------------------------------------------------------------------


def _reversal_run(lag: float = 0.004, spike: float = 40.0):
    """A sine reference [arcsec] and a table angle with a decaying error burst after each reversal, and the result."""
    t = np.round(np.arange(0.0, 4.0 + 1e-9, 1e-3), 9)
    amp, f = 1800.0, 0.5
    ref = amp * np.sin(2 * np.pi * f * t)
    v = amp * 2 * np.pi * f * np.cos(2 * np.pi * f * t)
    table = amp * np.sin(2 * np.pi * f * (t - lag))
    for k, tr in enumerate((0.5, 1.5, 2.5, 3.5)):
        s = t - tr
        burst = (spike + 5 * k) * (s / 0.03) * np.exp(1 - s / 0.03) * (s > 0)
        table -= np.sign(v) * burst
    m = reversal_metrics(t, ref, table, v, band=1.0)
    result = {"reversal_times_s": m["reversal_times_s"], "spikes_arcsec": m["spikes"], "windows_s": m["windows_s"],
              "peak_times_s": m["peak_times_s"], "peak_errors_arcsec": m["peak_errors"],
              "delays_s": m["delays_s"], "band_arcsec": 1.0, "reversal_spike_arcsec": m["spike_max"],
              "reversal_delay_s": m["delay_mean_s"], "reversal_rms_arcsec": m["rms_error"]}
    return t, ref, table, result


def test_reversal_figure_annotates_every_reversal_peak_with_the_metric_value():
    t, ref, table, result = _reversal_run()
    fig = plots.reversal_figure(result, t, ref, table, "test")
    peaks = _texts(fig, "reversal-peak")
    assert len(peaks) == len(result["reversal_times_s"]) == 4
    err = ref - table
    for text, spike, tr in zip(peaks, result["spikes_arcsec"], result["reversal_times_s"]):
        x, y = text.xy
        value = _number(text.get_text())
        assert abs(value) == pytest.approx(spike, abs=0.005)  # the metric's value, as written
        assert abs(y) == pytest.approx(spike, rel=1e-9)  # drawn at the sample that has it
        assert np.sign(value) == np.sign(err[np.searchsorted(t, x)])  # with the sign of the error there
        assert tr < x < tr + 0.2


def test_reversal_figure_has_angles_above_the_error_with_reversals_marked():
    t, ref, table, result = _reversal_run()
    fig = plots.reversal_figure(result, t, ref, table)
    top, bottom = fig.axes[:2]
    assert top.get_shared_x_axes().joined(top, bottom)
    assert {ln.get_label() for ln in top.get_lines()} >= {"reference", "table angle"}
    for ax in (top, bottom):
        vertical = sorted(ln.get_xdata()[0] for ln in ax.get_lines()
                          if len(ln.get_xdata()) == 2 and ln.get_xdata()[0] == ln.get_xdata()[1])
        assert vertical == pytest.approx(result["reversal_times_s"])
    assert "arcsec" in top.get_ylabel() and "arcsec" in bottom.get_ylabel() and "[s]" in bottom.get_xlabel()
    _labels_have_units(fig)


# --- ISO 230-2 -------------------------------------------------------------------------------------------


def _iso_result():
    rng = np.random.default_rng(230)
    targets = [0.0, 31.5, 90.0, 120.7, 145.4, 180.0, 238.3, 270.0, 324.9]
    up = 2.5 + 0.5 * rng.standard_normal((len(targets), 5))
    down = -2.5 + 0.5 * rng.standard_normal((len(targets), 5))
    metrics = evaluate(up, down)
    result = {"targets_deg": targets, "runs": 5, "deviations_up_arcsec": up.tolist(),
              "deviations_down_arcsec": down.tolist()}
    result.update({k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in metrics.items()})
    return result


def test_iso230_figure_writes_the_axis_values_of_the_result():
    result = _iso_result()
    fig = plots.iso230_figure(result, "test")
    (box,) = _texts(fig, "iso-metrics")
    text = box.get_text()
    for key in ("A", "B", "R", "E", "M"):
        assert f"{key} = {result[key]:.2f}{plots.ARCSEC}" in text


def test_iso230_figure_draws_both_directions_with_their_2s_bars():
    result = _iso_result()
    fig = plots.iso230_figure(result)
    ax = fig.axes[0]
    bars = [c for c in ax.containers if isinstance(c, matplotlib.container.ErrorbarContainer)]
    assert len(bars) == 2
    for container, mean, s in zip(bars, ("mean_up", "mean_down"), ("s_up", "s_down")):
        line = container.lines[0]
        assert line.get_ydata() == pytest.approx(result[mean])
        segments = container.lines[2][0].get_segments()
        assert [seg[1][1] - seg[0][1] for seg in segments] == pytest.approx(4 * np.asarray(result[s]))
    _labels_have_units(fig)


def test_iso230_legend_and_values_are_clear_of_the_data():
    fig = plots.iso230_figure(_iso_result())
    fig.canvas.draw()
    ax = fig.axes[0]
    axes_box = ax.get_window_extent()
    (box,) = _texts(fig, "iso-metrics")
    for artist in (ax.get_legend(), box):
        assert artist.get_window_extent().x0 >= axes_box.x1  # right of the plotting area


# --- lost motion -----------------------------------------------------------------------------------------


def _lost_motion_result(plus=(2.1, 2.3), minus=(-2.0, -2.2), positions=(0.0, 90.0)):
    p = [list(plus) for _ in positions]
    m = [list(minus) for _ in positions]
    per = [float(np.mean(a) - np.mean(b)) for a, b in zip(p, m)]
    return {"positions_deg": list(positions), "repeats": len(plus), "offsets_plus_side_arcsec": p,
            "offsets_minus_side_arcsec": m, "lost_motion_per_position_arcsec": per,
            "lost_motion_arcsec": float(np.mean(per))}


@pytest.mark.parametrize("sign", [1, -1])
def test_lost_motion_figure_states_the_sign_convention_and_the_values(sign):
    result = _lost_motion_result(plus=(sign * 2.1, sign * 2.3), minus=(-sign * 2.0, -sign * 2.2))
    fig = plots.lost_motion_figure(result)
    (box,) = _texts(fig, "lost-motion-convention")
    text = box.get_text()
    assert f"mean(from + side) {MINUS} mean(from {MINUS} side)" in text
    assert "> 0: the table stops short of the target" in text and "< 0: the table stops past the target" in text
    assert f"{result['lost_motion_arcsec']:+.3f}" in text
    values = [_number(t.get_text()) for t in _texts(fig, "lost-motion-value")]
    assert values == pytest.approx(result["lost_motion_per_position_arcsec"], abs=0.005)
    assert all(np.sign(v) == sign for v in values)
    _labels_have_units(fig)


# --- comparison matrix -----------------------------------------------------------------------------------


def _row(drive, loop, lost_motion, iso=True, **extra):
    row = {"drive": drive, "loop": loop, "status": "ok", "lost_motion_arcsec": lost_motion,
           "reversal_spike_arcsec": 20.0, "reversal_rms_arcsec": 3.0, "reversal_delay_s": 0.05}
    if iso:
        row.update({"iso_A_arcsec": 9.0, "iso_B_arcsec": 5.0, "iso_R_arcsec": 8.0})
    return {**row, **extra}


def _bar(fig, gid: str, panel: int = 0):
    (patch,) = [p for p in fig.axes[panel].patches if p.get_gid() == gid]
    return patch


def test_matrix_figure_keeps_signs_on_a_symlog_axis():
    rows = [_row("double", "semi", -5.5), _row("double", "full", -9.2), _row("single-b20", "semi", 16.3),
            _row("single-b20", "full", -0.14)]
    fig = plots.matrix_figure(rows)
    ax = fig.axes[0]
    assert ax.get_xscale() == "symlog"
    assert all(a.get_xscale() == "symlog" for a in fig.axes if "arcsec" in a.get_xlabel())
    for r in rows:
        patch = _bar(fig, f"{r['drive']}/{r['loop']}")
        end = patch.get_x() + patch.get_width()
        assert end == pytest.approx(r["lost_motion_arcsec"])
        # on the screen: a negative value ends left of (below) zero, a positive one right of it
        x_end, x_zero = ax.transData.transform([(end, 0.0), (0.0, 0.0)])[:, 0]
        assert (x_end < x_zero) == (r["lost_motion_arcsec"] < 0)


def test_matrix_figure_has_the_iso_panels_only_with_iso_values():
    with_iso = plots.matrix_figure([_row("double", "semi", 1.0)])
    without = plots.matrix_figure([_row("double", "semi", 1.0, iso=False)])
    assert any("ISO 230-2 A" in a.get_xlabel() for a in with_iso.axes)
    assert not any("ISO" in a.get_xlabel() for a in without.axes)
    assert any("delay [ms]" in a.get_xlabel() for a in without.axes)
    _labels_have_units(with_iso, skip_y=with_iso.axes)


def test_matrix_figure_stays_readable_with_16_drives_and_a_failed_cell():
    drives = [f"{kind}-b{b}" for kind in ("double", "ebias", "single", "double-ff") for b in (0, 5, 10, 20)]
    rows = [_row(d, lp, (-1) ** n * (n + 0.5)) for n, (d, lp) in enumerate((d, lp) for d in drives
                                                                            for lp in ("semi", "full"))]
    rows[3] = {"drive": rows[3]["drive"], "loop": rows[3]["loop"], "status": "error: solver failed"}
    fig = plots.matrix_figure(rows)
    fig.canvas.draw()
    ax = fig.axes[0]
    labels = ax.get_yticklabels()
    assert [t.get_text() for t in labels] == drives
    assert all(t.get_fontsize() >= 8 for t in labels)
    boxes = sorted((t.get_window_extent() for t in labels), key=lambda b: b.y0)
    assert all(lower.y1 <= upper.y0 for lower, upper in pairwise(boxes))  # no two drive names overlap
    assert any(t.get_text().strip() == "failed" for t in ax.texts)
    assert len([p for p in ax.patches if p.get_gid()]) == len(rows) - 1


def test_matrix_figure_marks_jammed_and_diverged_cells_and_explains_the_marks():
    jammed = _row("ebias-b20", "semi", -26.8, iso_A_arcsec=None, iso_B_arcsec=None, iso_R_arcsec=None,
                  status="jammed", raw_figures={"iso_A_arcsec": 2093304.85},
                  experiment_status={"lost_motion": "ok", "reversal": "ok", "iso230": "jammed"})
    div = _row("double-b0", "full", -4.0, reversal_spike_arcsec=None, status="diverged",
               experiment_status={"lost_motion": "ok", "reversal": "diverged", "iso230": "ok"})
    fig = plots.matrix_figure([_row("double", "semi", -4.1), jammed, div])
    panels = {a.get_xlabel(): a for a in fig.axes}
    iso_a = panels["ISO 230-2 A [arcsec]"]
    assert [t.get_text() for t in iso_a.texts if t.get_gid() == "ebias-b20/semi/jammed"] == [" jammed"]
    assert not [p for p in iso_a.patches if p.get_gid() == "ebias-b20/semi"]  # no bar for a figure that is no measurement
    assert iso_a.get_xlim()[1] < 1e4  # the raw 2e6 arcsec does not stretch the axis
    assert _bar(fig, "ebias-b20/semi", 0).get_width() == pytest.approx(-26.8)  # its lost motion is a measurement
    spike = next(a for label, a in panels.items() if "spike" in label)
    assert [t.get_text() for t in spike.texts if t.get_gid() == "double-b0/full/diverged"] == [" diverged"]
    (note,) = [t for t in fig.texts if t.get_gid() == "marks"]
    assert note.get_text().splitlines()[0].startswith("jammed: the table stopped farther from a target")
    assert note.get_text().splitlines()[1].startswith("diverged: the FMU refused a step")
    assert not [t for t in plots.matrix_figure([_row("double", "semi", 1.0)]).texts if t.get_gid() == "marks"]


# --- preload, limit-cycle map and the PNG writers --------------------------------------------------------


def _preload_result():
    rows = [{"preload_N": f, "lost_motion_arcsec": lm, "mesh_separated": sep}
            for f, lm, sep in ((500.0, 7.4, True), (1000.0, 5.8, True), (1500.0, 0.3, False), (2000.0, 0.3, False))]
    return {"rows": rows, "threshold_arcsec": 0.5, "analytic_preload_N": 1131.2, "steady_load_Nm": -400.0,
            "disturbance_Nm": 200.0, "frequency_Hz": 10.0, "smallest_sufficient_preload_N": 1500.0}


def test_preload_figure_names_threshold_analytic_and_found_preload():
    fig = plots.preload_figure(_preload_result())
    legend = " ".join(t.get_text() for t in fig.axes[0].get_legend().get_texts())
    assert "threshold 0.5" in legend and "1131 N" in legend and "1500 N" in legend and "left its flank" in legend
    _labels_have_units(fig)


def _map_result():
    kp, ki = [0.5, 1.0, 2.0], [0.0, 1.0, 4.0]
    cells = [(a, b) for a in kp for b in ki]  # kp-major, as limit_cycle_map orders its rows
    table = pd.DataFrame({"status": "ok", "lin.stable": [not (a == 2.0 and b == 4.0) for a, b in cells],
                          "limit_cycle": [b == 4.0 and a >= 1.0 for a, b in cells],
                          "m.rest_amplitude_arcsec": [50.0 if b == 4.0 else 1e-6 for a, b in cells]})
    design = {"drive": "single-b20", "loop": "full", "controller": "cascade", "gains": {"kv": 61.3, "ki_v": 2112.0}}
    summary = {"limit_cycles": 2, "points": 9, "max_bandwidth_without_limit_cycle_rad_s": 264.0,
               "threshold_arcsec": 0.1}
    return {"design": design, "kp": "kv", "ki": "ki_v", "kp_scales": kp, "ki_scales": ki, "table": table,
            "summary": summary}


def test_limit_cycle_map_hatches_unstable_cells_and_crosses_limit_cycles():
    fig = plots.limit_cycle_figure([_map_result()])
    ax = fig.axes[0]
    hatched = [(p.get_x(), p.get_y()) for p in ax.patches if p.get_hatch()]
    assert hatched == [(2, 2)]  # kv x2, ki_v x4
    crosses = sorted(t.get_position() for t in ax.texts if t.get_text() == "\u00d7")
    assert crosses == [(1.5, 2.5), (2.5, 2.5)]
    assert "1/s" in ax.get_xlabel() and "N\u00b7m/rad" in ax.get_ylabel()


def test_limit_cycle_map_marks_points_that_diverged_or_failed():
    r = _map_result()
    r["table"].loc[8, "status"] = ("error: SimulationError: FMU call failed at step 40 (t = 0.04 s): fmi2DoStep "
                                   "failed; FMU log: [error] state diverged within the step (internal step 1e-05 s)")
    r["table"].loc[0, "status"] = "error: RuntimeError: no FMU instance on this worker"
    assert plots.map_marks(r) == {(2, 2): "diverged", (0, 0): "failed"}  # kv x2 / ki_v x4, kv x0.5 / ki_v x0
    fig = plots.limit_cycle_figure([r])
    marks = sorted((t.get_text(), t.get_position()) for t in fig.axes[0].texts if (t.get_gid() or "").startswith("mark/"))
    assert marks == [("diverged", (2.5, 2.5)), ("failed", (0.5, 0.5))]
    legend = " ".join(t.get_text() for t in fig.legends[0].get_texts())
    assert "diverged: the FMU refused a step with its divergence guard" in legend
    assert "diverged:" not in " ".join(t.get_text() for t in plots.limit_cycle_figure([_map_result()]).legends[0].get_texts())


def test_plot_writers_write_pngs(tmp_path):
    t, ref, table, rev = _reversal_run()
    written = [plots.reversal_plot(rev, t, ref, table, tmp_path / "reversal.png"),
               plots.iso230_plot(_iso_result(), tmp_path / "iso230.png"),
               plots.lost_motion_plot(_lost_motion_result(), tmp_path / "lost-motion.png"),
               plots.preload_plot(_preload_result(), tmp_path / "preload.png"),
               plots.matrix_plot([_row("double", "semi", -1.0)], tmp_path / "matrix.png"),
               plots.limit_cycle_heatmap([_map_result()], tmp_path / "map.png")]
    for path in written:
        assert path.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not plt.get_fignums()  # the writers close their figures
    assert math.isfinite(rev["reversal_spike_arcsec"])


def test_symlog_ticks_stay_few_when_one_cell_is_a_million_arcsec():
    """A jammed cell (ISO A 2e6 arcsec) must not crowd the tick labels into each other."""
    from harness.experiments.plots import _symlog_ticks

    ticks = _symlog_ticks(-30.0, 6.3e7)
    positive = [t for t in ticks if t > 0]
    assert 0.0 in ticks and len(positive) <= 4 and max(positive) >= 1e6
    assert _symlog_ticks(0.0, 300.0) == [0.0, 1.0, 10.0, 100.0]
