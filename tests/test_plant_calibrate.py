"""The calibration's plumbing: bounds, the preset it writes, its report, the command's checks.
(The fit itself takes minutes: ``crs-gym calibrate``.)"""

from __future__ import annotations

import json

import numpy as np
import pytest

from agents.experiments import calibrate as cal
from agents.experiments.commands.calibrate import main
from crs_gym.presets import load_plant


def test_unit_cube_maps_onto_the_bounds() -> None:
    low, high = cal.physical(np.zeros(len(cal.PARAMETERS))), cal.physical(np.ones(9))
    for b in cal.PARAMETERS:
        assert (low[b.name], high[b.name]) == (b.low, b.high)
    clipped = cal.physical(np.full(9, 2.0))  # CMA-ES may step outside: clipped to the bound
    assert all(clipped[b.name] == b.high for b in cal.PARAMETERS)
    with pytest.raises(ValueError, match="x must hold 9 numbers"):
        cal.physical([0.5, 0.5])


def test_written_preset_loads_and_carries_the_fitted_values(tmp_path) -> None:
    values = cal.physical(np.linspace(0.1, 0.9, 9))
    fit = cal.Calibration(values, 0.5, {"ff": [1.0, 1.0, 1.0], "ct": None}, [0.9, 0.5], 16)
    path = tmp_path / "plant.json"
    path.write_text(json.dumps(cal.preset_document(fit)))
    _, plant = load_plant(path)
    _, paper = load_plant("paper")
    np.testing.assert_allclose(
        plant["joint_coulomb"], [values[f"joint_coulomb_{j}"] for j in (1, 2, 3)]
    )
    np.testing.assert_allclose(plant["stiffness"], paper["stiffness"] * values["stiffness_scale"])
    assert plant["delay_steps"][0] == round(values["delay_steps"])
    np.testing.assert_array_equal(plant["damping"], paper["damping"])  # not fitted: the preset's
    doc = json.loads(path.read_text())
    assert "fitted by crs-gym calibrate" in doc["parameters"]["brush_drop"]["source"]
    report = cal.report_markdown(fit)
    assert "| FF | 1 | 1.75 | 1.000 | -42.9% |" in report
    assert "| CT | 2 | 1.05 | terminated | - |" in report


def test_command_checks_its_output_paths_before_any_work(tmp_path, capsys) -> None:
    blocker = tmp_path / "file"
    blocker.write_text("")
    rc = main(["--out-plant", str(blocker / "plant.json"), "--generations", "1"])
    assert rc == 2
    assert "crs-gym calibrate: error:" in capsys.readouterr().err
