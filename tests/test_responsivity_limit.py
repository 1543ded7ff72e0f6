"""A detector's responsivity at unit gain cannot exceed the quantum limit q lambda / (h c)
(one electron a photon, quantum efficiency 1): 0.4194 A/W at 520 nm. Until fresh18 (25 Dec
2026) any value up to 2 A/W ran, e.g. 0.6 A/W at 520 nm (eta = 1.43), 3.1 dB of optical
margin from nowhere. The limit here is computed from the SI constants, not the package's."""

import pytest
from helpers import refused, scenario

from uwoc_mj.errors import UserInputError

Q, H, C = 1.602176634e-19, 6.62607015e-34, 299792458.0


def _limit(wavelength_nm: float) -> float:
    return Q * wavelength_nm * 1e-9 / (H * C)


def test_the_quantum_limit_by_hand():
    assert _limit(520.0) == pytest.approx(0.41941, abs=1e-5)
    assert _limit(450.0) == pytest.approx(0.36295, abs=1e-5)


@pytest.mark.parametrize("kind, wavelength", [("pin", 520.0), ("apd", 450.0)])
def test_a_responsivity_above_the_quantum_limit_is_refused(kind, wavelength):
    over = _limit(wavelength) * 1.001
    with pytest.raises(UserInputError, match="receiver.detector.responsivity_a_w") as err:
        scenario(transmitter={"wavelength_nm": wavelength},
                 receiver={"detector": {"kind": kind, "responsivity_a_w": over}})
    assert f"{_limit(wavelength):.4g} A/W" in str(err.value)
    # at the limit and below it runs
    scenario(transmitter={"wavelength_nm": wavelength},
             receiver={"detector": {"kind": kind, "responsivity_a_w": _limit(wavelength) * 0.999}})


def test_the_command_refuses_it_with_exit_2_naming_the_key(tmp_path, capsys):
    err = refused(tmp_path, capsys, 'name = "r"\n[receiver.detector]\nresponsivity_a_w = 0.6\n')
    assert "receiver.detector.responsivity_a_w" in err and "quantum limit" in err
    assert "0.4194 A/W" in err and "eta = 1.43" in err


def test_every_shipped_default_is_within_the_limit():
    """The parts' curves (S1223-01, the scaled S12023-10) over 400-700 nm."""
    from uwoc_mj.sim.hardware import build_link
    for kind in ("pin", "apd"):
        for wl in range(400, 701, 10):
            s = scenario(transmitter={"wavelength_nm": float(wl)},
                         receiver={"detector": {"kind": kind}})
            assert 0.0 < build_link(s).data_detector.responsivity_a_w < _limit(float(wl))
