"""benchmarks/zoo.py's draw: each case from its own stream (``case_rng``), so a budget that
changes for one case redraws that case only (docs/zoo.md, "What a case draws")."""

import pytest


@pytest.fixture
def zoo(load_benchmark):
    return load_benchmark("zoo")


def test_the_draw_is_the_same_every_time_and_every_case_closes_its_budget(zoo):
    first, again = zoo.draw_zoo(8, 2026), zoo.draw_zoo(8, 2026)
    assert [c["table"] for c in first] == [c["table"] for c in again]
    assert [c["info"]["index"] for c in first] == list(range(8))
    assert all(zoo.budget_closes(c["table"])[0] for c in first)
    assert [c["info"]["family"] for c in first[:8:2]] == list(zoo.FAMILIES)
    assert first[0]["table"] != zoo.draw_zoo(1, 2027)[0]["table"]


def test_a_case_redrawn_moves_no_other_case(zoo, monkeypatch):
    """Case 2's first draw refused by a stricter budget: case 2 is drawn again from its next
    stream, the cases after it are what they were (one generator for all moved every one)."""
    before = zoo.draw_zoo(6, 2026)
    refused = before[2]["table"]
    closes = zoo.budget_closes
    monkeypatch.setattr(zoo, "budget_closes",
                        lambda table: (False, 1.0) if table == refused else closes(table))
    after = zoo.draw_zoo(6, 2026)
    assert after[2]["table"] != refused
    assert after[2]["info"]["attempt"] > before[2]["info"]["attempt"]
    for k in (0, 1, 3, 4, 5):
        assert after[k]["table"] == before[k]["table"], k


def test_a_case_that_never_closes_stops_with_its_number(zoo, monkeypatch):
    monkeypatch.setattr(zoo, "budget_closes", lambda table: (False, 1.0))
    with pytest.raises(RuntimeError, match="zoo case 0"):
        zoo.draw_zoo(1, 2026)
