"""The calibration's plumbing: bounds, the preset it writes, its report, the command's checks.
(The fit itself takes minutes: ``crs-gym calibrate``.)"""

from __future__ import annotations

import json

import numpy as np
import pytest

from agents.experiments import calibrate as cal
from agents.experiments import identifications as ids
from agents.experiments.commands.calibrate import build_parser, main
from agents.experiments.paper.identifiability import read_identified
from crs_gym.presets import load_plant, preset_path


def test_unit_cube_maps_onto_the_bounds() -> None:
    n = len(ids.PARAMETERS)
    low, high = cal.physical(np.zeros(n)), cal.physical(np.ones(n))
    for b in ids.PARAMETERS:
        assert (low[b.name], high[b.name]) == (b.low, b.high)
    clipped = cal.physical(np.full(n, 2.0))  # CMA-ES may step outside: clipped to the bound
    assert all(clipped[b.name] == b.high for b in ids.PARAMETERS)
    with pytest.raises(ValueError, match=f"x must hold {n} numbers"):
        cal.physical([0.5, 0.5])


def test_the_gain_bound_is_an_option_and_reaches_the_preset(tmp_path, capsys) -> None:
    wide = ids.parameters(800.0)
    assert [b.high for b in wide if b.name.startswith("kp_")] == [800.0] * 3
    assert [b for b in wide if not b.name.startswith("kp_")] == [
        b for b in ids.PARAMETERS if not b.name.startswith("kp_")
    ]
    assert cal.physical(np.ones(len(wide)), wide)["kp_2"] == 800.0
    values = cal.physical(np.full(len(wide), 0.5), wide)
    fit = cal.Calibration(values, 0.1, {"ff": [1.0] * 3, "ct": [1.0] * 3}, [0.1], 8, {}, wide)
    assert "within [25, 800] V/rad" in cal.preset_document(fit)["gains"]["source"]
    assert "| kp_1 | 412.5 | [25, 800] |" in cal.report_markdown(fit)
    with pytest.raises(ValueError, match=r"kp_max=20.0 must be a finite gain above 25 V/rad"):
        ids.parameters(20.0)
    rc = main(["--kp-max", "20", "--generations", "1", "--out-plant", str(tmp_path / "p.json"),
               "--out-report", str(tmp_path / "r.md")])  # fmt: skip
    assert rc == 2 and "kp_max=20.0 must be a finite gain" in capsys.readouterr().err
    assert not (tmp_path / "p.json").exists()
    parser_default = next(a.default for a in build_parser()._actions if a.dest == "kp_max")
    assert parser_default == ids.KP_MAX


def test_every_bound_lies_in_the_typical_range_the_base_preset_documents() -> None:
    doc = json.loads(preset_path(cal.BASE_PRESET).read_text())["parameters"]
    for b in ids.PARAMETERS:
        key = b.name.rsplit("_", 1)[0] if b.name.startswith("joint_coulomb") else b.name
        if key in doc:
            lo, hi = doc[key]["typical"]
            assert lo <= b.low < b.high <= hi, b.name


def _fit() -> cal.Calibration:
    values = cal.physical(np.linspace(0.1, 0.9, len(ids.PARAMETERS)))
    rms = {"ff": [1.0, 1.0, 1.0], "ct": None}
    return cal.Calibration(values, 0.5, rms, [0.9, 0.5], 16, {"no compute delay": rms})


def test_written_preset_loads_and_carries_the_fitted_values(tmp_path) -> None:
    fit = _fit()
    values = fit.values
    path = tmp_path / "plant.json"
    path.write_text(json.dumps(cal.preset_document(fit)))
    _, plant = load_plant(path)
    _, base = load_plant(cal.BASE_PRESET)
    np.testing.assert_allclose(
        plant["joint_coulomb"], [values[f"joint_coulomb_{j}"] for j in (1, 2, 3)]
    )
    np.testing.assert_allclose(plant["brush_drop"], values["brush_drop"])
    for key in ("stiffness", "damping", "delay_steps", "lugre_sigma0"):  # not fitted
        np.testing.assert_array_equal(plant[key], base[key])
    doc = json.loads(path.read_text())
    assert "fitted by crs-gym calibrate" in doc["parameters"]["brush_drop"]["source"]
    assert doc["calibrated"] is True and doc["name"] == "paper-friction"
    kp = [float(f"{values[f'kp_{j}']:.4g}") for j in (1, 2, 3)]
    assert doc["gains"]["kp"] == kp and doc["gains"]["kd"] == [cal.KD] * 3
    report = cal.report_markdown(fit)
    assert "| FF | 1 | 1.75 | 1.000 | -42.9% |" in report
    assert "| CT | 2 | 1.05 | terminated | - |" in report
    row = "| no compute delay | 1.000 (+0.0%) | 1.000 (+0.0%) | 1.000 (+0.0%) | terminated"
    assert row in report


def test_the_fitted_plant_reproduces_its_report() -> None:
    """The shipped paper preset, its identification's values and the gains read from its file,
    gives the errors its fit reported (to 2 % on each: the report's runs used the gains before
    rounding them to 4 digits)."""
    doc = json.loads(preset_path("paper").read_text())
    fit = read_identified("paper")
    rms = cal.measure(fit.values, bounds=ids.parameters(name=fit.name))
    assert cal.cost_of(rms) == pytest.approx(doc["fit"]["cost"], rel=0.05)
    for name in cal.TARGETS:
        np.testing.assert_allclose(rms[name], doc["fit"]["rms"][name], rtol=0.02)


def test_command_checks_its_output_paths_before_any_work(tmp_path, capsys) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    rc = main(["--out-plant", str(blocker / "plant.json"), "--generations", "1"])
    assert rc == 2
    assert "crs-gym calibrate: error:" in capsys.readouterr().err


def test_the_cost_is_the_squared_residuals_plus_the_excess_over_the_tolerance() -> None:
    inside = {k: [t * 1.1 for t in target] for k, target in cal.TARGETS.items()}
    assert cal.cost_of(inside) == pytest.approx(6 * 0.1**2)  # all six 10 % high
    outside = {**inside, "ct": [cal.TARGETS["ct"][0] * 0.8, *inside["ct"][1:]]}
    assert cal.cost_of(outside) == pytest.approx(5 * 0.1**2 + 0.2**2 + 1000.0 * 0.05**2)
    assert cal.cost_of({**inside, "ff": None}) == cal.FAILED_COST
