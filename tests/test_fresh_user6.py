"""A sixth new user's bad inputs: each is refused with the file, the dotted key and what was
expected (exit 2, no traceback, no folder), where the loader had taken it or said less."""

from __future__ import annotations

import pytest

from uwoc_mj.cli import main
from uwoc_mj.errors import UserInputError
from uwoc_mj.scenario import from_dict


def test_axes_in_the_other_order_are_refused_naming_the_key(tmp_path, capsys):
    """``axes = ["tilt", "pan"]`` ran as a two-axis gimbal whose Gymnasium observation named
    the pan angles tilt and the tilt angles pan (the names follow the list, the values the
    gimbal's pan-then-tilt order); the message already said ["pan"] or ["pan", "tilt"]."""
    with pytest.raises(UserInputError, match=r'receiver\.axes: expected \["pan"\] or '
                                             r'\["pan", "tilt"\], got \[.tilt., .pan.\]'):
        from_dict({"receiver": {"axes": ["tilt", "pan"]}}, "test")
    path = tmp_path / "axes.toml"
    path.write_text('[receiver]\naxes = ["tilt", "pan"]\n')
    out = tmp_path / "r"
    assert main(["run", str(path), "--out", str(out), "--duration-s", "0.5"]) == 2
    err = capsys.readouterr().err
    assert f"{path}: receiver.axes: expected" in err and "Traceback" not in err
    assert not out.exists()
    assert from_dict({"receiver": {"axes": ["pan", "tilt"]}}, "test").receiver.axes == (
        "pan", "tilt")


def test_the_schema_refuses_axes_in_the_other_order_as_the_loader_does():
    jsonschema = pytest.importorskip("jsonschema")
    from uwoc_mj.scenario import json_schema

    validator = jsonschema.Draft202012Validator(json_schema())
    assert not validator.is_valid({"receiver": {"axes": ["tilt", "pan"]}})
    assert validator.is_valid({"receiver": {"axes": ["pan", "tilt"]}})
    assert validator.is_valid({"receiver": {"axes": ["pan"]}})


def test_a_sweep_grid_value_that_is_not_an_array_names_its_key(tmp_path, capsys):
    """``[sweep.grid]`` with ``duration_s = 5.0`` said only "sweep.grid: expected a table of
    non-empty arrays": the message names the grid key and the value given."""
    path = tmp_path / "study.toml"
    path.write_text('duration_s = 1.0\n[sweep.grid]\n"water.preset" = ["coastal"]\n'
                    "duration_s = 5.0\n")
    out = tmp_path / "sw"
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert f"{path}: sweep.grid.duration_s: expected a non-empty array" in err
    assert "got 5.0" in err and "Traceback" not in err
    assert not out.exists()
    path.write_text('[sweep.grid]\n"water.preset" = []\n')
    assert main(["sweep", str(path), "--out", str(out)]) == 2
    assert f"{path}: sweep.grid.water.preset: expected a non-empty array" in (
        capsys.readouterr().err)


def test_a_misspelt_shipped_name_gets_the_nearest_name(capsys):
    """``uwoc-mj check defualt`` listed the 26 shipped names without saying which was meant,
    unlike a misspelt key; a path that does not exist gets no guess."""
    assert main(["check", "defualt"]) == 2
    err = capsys.readouterr().err
    assert "defualt: no such scenario file" in err and "(did you mean 'default'?)" in err
    assert main(["run", "two_axes.toml", "--duration-s", "0.5"]) == 2
    assert "(did you mean 'two_axis'?)" in capsys.readouterr().err
    assert main(["check", "/nonexistent/defualt.toml"]) == 2
    err = capsys.readouterr().err
    assert "did you mean" not in err and "Traceback" not in err
