"""An eighth new user's mistakes in the tracker, controller and gimbal keys, each refused with
the file, the dotted key and what was expected (exit 2, no traceback, no folder), where the
loader had named the key but not what to write."""

from __future__ import annotations

import pytest
from helpers import refused as _refused

from uwoc_mj.cli import main
from uwoc_mj.errors import UserInputError
from uwoc_mj.scenario import from_dict


def test_a_kind_in_upper_case_gets_the_kind_in_lower_case(tmp_path, capsys):
    """``--controller LQR`` listed the kinds but, unlike ``Belief``, suggested none (difflib
    finds no likeness between 'LQR' and 'lqr')."""
    err = _refused(tmp_path, capsys, 'name = "mine"\n', "--controller", "LQR")
    assert "controller.kind: expected one of 'lqr'" in err
    assert "got 'LQR' (did you mean 'lqr'?)" in err
    with pytest.raises(UserInputError, match=r"got 'PI' \(did you mean 'pi'\?\)"):
        from_dict({"controller": {"kind": "PI"}}, "test")


def test_a_controller_named_as_the_estimator_says_which_family_it_is(tmp_path, capsys):
    err = _refused(tmp_path, capsys, '[estimator]\nkind = "lqr"\n')
    assert "estimator.kind: expected one of 'circular_scan', 'belief'" in err
    assert "got 'lqr' ('lqr' is a kind of controller, not of estimator)" in err
    with pytest.raises(UserInputError, match=r"controller\.kind: .*got 'belief' \('belief' "
                                             r"is a kind of estimator, not of controller\)"):
        from_dict({"controller": {"kind": "belief"}}, "test")


def test_a_choice_given_as_true_lists_the_choices_in_toml_spelling(tmp_path, capsys):
    """``compensation = true`` said "expected a string, got True": neither the words the
    key takes nor the value as the file wrote it."""
    err = _refused(tmp_path, capsys, "[receiver.gimbal]\ncompensation = true\n")
    assert ("receiver.gimbal.compensation: expected one of 'auto', 'on', 'off', got true"
            in err)
    with pytest.raises(UserInputError, match=r"estimator\.kind: expected one of "
                                             r"'circular_scan', .*'target_motion', got 3$"):
        from_dict({"estimator": {"kind": 3}}, "test")
    with pytest.raises(UserInputError, match=r"name: expected a string, got 7$"):
        from_dict({"name": 7}, "test")


def test_a_supervisor_table_is_pointed_at_the_estimator_keys_it_holds(tmp_path, capsys):
    """The supervisor's settings are estimator keys; ``[supervisor]`` said only "unknown
    key", with no near name to suggest."""
    err = _refused(tmp_path, capsys, "[supervisor]\nsearch_after_s = 1.0\nsearch = true\n")
    assert ("supervisor: unknown key; its keys (search_after_s, search) are keys of "
            "[estimator]: write them there (estimator.search_after_s, estimator.search)"
            in err)
    with pytest.raises(UserInputError, match=r"^test: tracker: unknown key; its keys "
                                             r"\(kind, grid_points\) are keys of \[estimator\]: "
                                             r"write them there \(estimator\.kind, "
                                             r"estimator\.grid_points\)$"):
        from_dict({"tracker": {"kind": "belief", "grid_points": 41}}, "test")
    with pytest.raises(UserInputError, match=r"lens: unknown key; its keys \(focal_length_m\) "
                                             r"are keys of \[receiver\]: write them there "
                                             r"\(receiver\.focal_length_m\)$"):
        from_dict({"lens": {"focal_length_m": 0.02}}, "test")
    with pytest.raises(UserInputError, match=r"^test: supervisor: unknown key \(the keys of "
                                             r"the file's top level: name, duration_s, seed, "
                                             r"\[physics\], .*\[\[bubble_plumes\]\]\)$"):
        from_dict({"supervisor": {"patience_s": 1.0}}, "test")
    with pytest.raises(UserInputError, match=r"^test: controler: unknown key; did you mean "
                                             r"'controller'\?$"):
        from_dict({"controler": {"kind": "lqr"}}, "test")
    with pytest.raises(UserInputError, match=r"^test: loop: unknown key; its keys \(q_diag\) "
                                             r"are keys of \[estimator\] or \[controller\]$"):
        from_dict({"loop": {"q_diag": [30.0, 1.0]}}, "test")
    with pytest.raises(UserInputError, match=r"^test: loop: unknown key \(the keys of the "
                                             r"file's top level: name, .*\)$"):
        from_dict({"loop": {"kind": "x"}}, "test")


def test_a_sweep_controller_list_names_the_kind_it_does_not_know(tmp_path, capsys):
    """``--controllers lqr,LQG,belief`` repeated the list back; it now says which entries are
    no controller, the nearest kind and the family a tracker's name belongs to."""
    out = tmp_path / "sw"
    with pytest.raises(SystemExit) as stop:
        main(["sweep", "default", "--controllers", "lqr,LQG,belief", "--seeds", "0",
              "--out", str(out)])
    assert stop.value.code == 2
    err = capsys.readouterr().err
    assert "argument --controllers: expected a comma-separated list of lqr, p" in err
    assert "'LQG' is none of them (did you mean 'lqr'?)" in err
    assert "'belief' is none of them ('belief' is a kind of estimator, not of controller)" in err
    assert "Traceback" not in err and not out.exists()
    with pytest.raises(UserInputError, match=r"Duration_S: unknown key; did you mean "
                                             r"'duration_s'\?"):
        from_dict({"Duration_S": 5.0}, "test")


def test_check_refuses_a_motion_length_beside_no_motion(capsys):
    """``check --no-motion --motion-s 5`` ran the check without motion and said nothing of
    the seconds asked for."""
    assert main(["check", "default", "--no-motion", "--motion-s", "5"]) == 2
    err = capsys.readouterr().err
    assert ("--motion-s: seconds of the motion to simulate, and --no-motion simulates none: "
            "expected one of the two, got --no-motion --motion-s 5") in err
    assert "Traceback" not in err
    assert main(["check", "default", "--no-motion"]) in (0, 1)
