"""The evaluation's figures: written as PNG when the rows support them, sway only when swept."""

from picksim.sim.evaluation.eval_plots import write_plots
from tests.sim.evaluation.test_eval_stats import _row


def _rows(sways):
    rows = []
    for sway in sways:
        for s in range(3):
            rows.append({**_row("de-astar", s, 3 - s % 2, 4), "sway": sway})
    return rows


def test_plots_without_sweep(tmp_path):
    names = write_plots(_rows([0.0]), tmp_path)
    assert names == ["success.png", "planning_time.png", "path_length.png"]
    for n in names:
        assert (tmp_path / n).read_bytes()[:4] == b"\x89PNG"


def test_sway_plot_when_swept(tmp_path):
    names = write_plots(_rows([0.0, 0.02, 0.05]), tmp_path)
    assert "sway.png" in names and (tmp_path / "sway.png").stat().st_size > 1000


def test_all_picked_plots(tmp_path):
    """Success 100%: the Wilson upper bound may round 1e-16 below the rate (was a crash)."""
    rows = [
        {**_row(p, s, n, n), "fruits_total": n, "sway": sw}
        for p in ("de-astar", "improved-astar")
        for s, n in enumerate((4, 11, 12))  # 27 of 27: rounds badly
        for sw in (0.0, 0.05)
    ]
    names = write_plots(rows, tmp_path)
    assert "success.png" in names and "sway.png" in names
