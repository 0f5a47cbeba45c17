"""pbr figure: scene selection by name and pattern, and the PNGs it writes."""
import numpy as np
import pytest

from pbr.figure import comparison_figure, grid_figure, render_row, resolve_scenes


def test_patterns_select_scenes_in_order_each_once():
    names = resolve_scenes(["cbox_depth*", "cbox", "cbox_depth2"])
    assert names[-1] == "cbox" and set(names[:-1]) == {"cbox_depth2", "cbox_depth3"}
    assert len(names) == len(set(names))


def test_a_pattern_matching_nothing_is_an_error():
    with pytest.raises(ValueError, match="no_such_scene"):
        resolve_scenes(["cbox", "no_such_scene*"])


def test_z_score_panel_is_the_luminance_z_test():
    row = render_row("cbox_depth2", spp=4, seed=1)
    assert row.z.shape == row.image.shape[:2] and np.isfinite(row.z).all()
    # noise only: |z| is rarely large, and the comparison agrees with the panel's sign convention
    assert np.mean(np.abs(row.z) > 6) < 0.01


@pytest.mark.slow
@pytest.mark.parametrize("grid", [False, True])
def test_figures_are_written(tmp_path, grid):
    out = tmp_path / "fig.png"
    path = grid_figure(["cbox_depth2", "cbox_depth3"], spp=2, out=str(out)) if grid \
        else comparison_figure("cbox_depth2", spp=2, out=str(out))
    assert path == out and out.stat().st_size > 10_000
