"""`uwoc-mj paper`: its outputs, and numbers that follow from the setup."""

import json

import pytest

from uwoc_mj.cli import main
from uwoc_mj.paper.experiments import PaperSetup, table2


@pytest.fixture(scope="module")
def paper_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("paper")
    assert main(["paper", "--out", str(out), "--seeds", "3"]) == 0
    return out


def test_paper_json_has_the_contract(paper_dir):
    result = json.loads((paper_dir / "paper.json").read_text())
    assert [round(k, 4) for k in result["k_lqr"]] == [0.1287, 0.5764]
    t2 = result["table2"]
    assert t2["seeds"] == 3
    for kind in ("lqr", "p"):
        assert set(t2[kind]) >= {"x2_rmse", "x3_rmse", "x2_true_rmse", "x3_true_rmse"}
    assert set(t2["improvement_pct"]) == {"x2", "x3"}
    assert t2["spread"]["lqr_x2_rmse"]["min"] <= t2["lqr"]["x2_rmse"]
    assert t2["improvement_pct"]["x2"] == pytest.approx(
        100 * (t2["p"]["x2_rmse"] - t2["lqr"]["x2_rmse"]) / t2["lqr"]["x2_rmse"])
    assert set(result["readings"]) == {"deg", "rad"}


def test_figures_are_real_pngs(paper_dir):
    for sub in ("", "radian_reading/"):
        for n in range(4, 10):
            data = (paper_dir / f"{sub}fig{n}.png").read_bytes()
            assert data[:8] == b"\x89PNG\r\n\x1a\n"
            assert len(data) > 20_000


def test_report_puts_our_numbers_beside_the_papers(paper_dir):
    report = (paper_dir / "report.md").read_text()
    result = json.loads((paper_dir / "paper.json").read_text())
    assert "0.7886" in report and "18.09" in report
    assert f"{result['table2']['lqr']['x2_rmse']:.4f}" in report
    assert "## Assumptions" in report


def test_table2_is_reproducible_and_lqr_beats_p_in_the_radian_reading():
    a = table2(PaperSetup(angle_unit="rad"), seeds=5)
    b = table2(PaperSetup(angle_unit="rad"), seeds=5)
    assert a == b
    assert a["lqr"]["x2_rmse"] < a["p"]["x2_rmse"]
    assert a["lqr"]["x3_rmse"] < a["p"]["x3_rmse"]


def test_bad_seed_count_exits_2(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["paper", "--seeds", "0"])
    assert exit_info.value.code == 2
    assert "positive integer" in capsys.readouterr().err


@pytest.mark.parametrize("moment", ["savefig", "replace"])
def test_a_stop_while_a_figure_is_written_leaves_no_half_written_png(tmp_path, monkeypatch,
                                                                     moment):
    import matplotlib.pyplot as plt

    from uwoc_mj.paper import figures

    fig = plt.figure()
    real = fig.savefig

    def half_then_stop(path, **kwargs):
        real(path, **kwargs)
        path.write_bytes(path.read_bytes()[:100])  # half-written, as a stop mid-write leaves
        raise KeyboardInterrupt

    def stop(*args):
        raise KeyboardInterrupt

    if moment == "savefig":
        monkeypatch.setattr(fig, "savefig", half_then_stop)
    else:
        monkeypatch.setattr(figures.os, "replace", stop)
    with pytest.raises(KeyboardInterrupt):
        figures._save(fig, tmp_path / "fig4.png")
    assert list(tmp_path.iterdir()) == []
    assert not plt.fignum_exists(fig.number)
