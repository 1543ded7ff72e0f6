"""benchmarks/traces_compare.py: two traces compared column by column, by name, a column
only one of them has reported instead of failing the comparison."""

import pytest


@pytest.fixture(scope="module")
def tool(load_benchmark):
    return load_benchmark("traces_compare")


OLD = "t_s,tx_x_m,v_d\n0,1,2.5\n0.1,1,2.75\n"


def test_added_columns_are_named_and_the_shared_ones_compared(tool):
    same = "t_s,tx_x_m,rx_x_m,rx_y_m,v_d\n0,1,0,0,2.5\n0.1,1,0,0.01,2.75\n"
    assert tool.compare_traces(OLD, same) == (
        "trace identical in every shared column (columns added: rx_x_m, rx_y_m)")
    moved = "t_s,tx_x_m,rx_x_m,v_d\n0,1,0,2.5\n0.1,1,0,3.0\n"
    assert tool.compare_traces(OLD, moved) == (
        f"trace differs from row 2 in v_d, worst relative {0.25 / 3.0:.3g} (columns added: "
        "rx_x_m)")


def test_identical_removed_and_reordered_columns(tool):
    assert tool.compare_traces(OLD, OLD) == "trace identical"
    assert tool.compare_traces(OLD, "t_s,v_d\n0,2.5\n0.1,2.75\n") == (
        "trace identical in every shared column (columns removed: tx_x_m)")
    assert tool.compare_traces(OLD, "t_s,v_d,tx_x_m\n0,2.5,1\n0.1,2.75,1\n") == (
        "trace identical in every shared column (columns reordered)")
    assert tool.compare_traces(OLD, "t_s,tx_x_m,v_d\n0,1,2.5\n") == "trace: row count differs"


def test_a_metric_only_one_run_has_is_named(tool):
    text = tool.compare_metrics({"a": 1.0, "gone": 2, "wall_time_s": 1.0},
                                {"a": 1.5, "held_fraction": 0.5, "wall_time_s": 9.0})
    assert text == ("metrics worst relative 0.333 (a) (metrics added: held_fraction) "
                    "(metrics removed: gone)")
