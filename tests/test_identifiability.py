"""The identifiability map: identifications selectable in the fit, fitted plant files read back
with their checks, the default's criterion, the tables and the command's checks."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

from agents.experiments import calibrate as cal
from agents.experiments import identifications as ids
from agents.experiments.commands.identifiability import default_plants, main
from agents.experiments.paper import paper_numbers as paper
from agents.experiments.paper.claims import claims
from agents.experiments.paper.identifiability import (
    Identified,
    choose_default,
    claims_long,
    determined,
    identifications_table,
    read_identified,
    run_identifiability,
    summary_markdown,
    table2_rows,
)
from agents.experiments.paper.runs import Settings
from agents.experiments.paper.sensitivity import member_series
from crs_gym.presets import load_plant, preset_path
from tests.test_claims import paper_run
from tests.test_sensitivity import _records


def _fit(name: str, u: float = 0.3) -> cal.Calibration:
    bounds = ids.parameters(name=name)
    values = cal.physical(np.full(len(bounds), u), bounds)
    rms: dict[str, list[float] | None] = {"ff": [1.7, 0.9, 1.5], "ct": [1.8, 1.0, 1.9]}
    return cal.Calibration(values, 0.02, rms, [0.1, 0.02], 20, {}, bounds, name)


def _write(tmp_path: Path, doc: dict, name: str = "plant.json") -> Path:
    path = tmp_path / name
    path.write_text(json.dumps(doc))
    return path


def test_every_identification_is_bounded_inside_the_typical_ranges() -> None:
    typical = json.loads(preset_path(cal.BASE_PRESET).read_text())["parameters"]
    for ident in ids.IDENTIFICATIONS.values():
        for b in ident.effects:
            lo, hi = typical[b.parameter]["typical"]
            assert lo <= b.low < b.high <= hi, (ident.name, b.name)
        assert [b.name for b in ident.bounds()][-3:] == ["kp_1", "kp_2", "kp_3"]
    # four alternatives beside the shipped one, three with an effect a map cannot represent
    assert len(ids.IDENTIFICATIONS) >= 5
    assert sum(bool(i.memory) for i in ids.IDENTIFICATIONS.values()) >= 2
    assert ids.parameters() == ids.PARAMETERS == ids.IDENTIFICATIONS["friction"].bounds()


def test_an_identification_is_checked_when_made() -> None:
    one = ids.Bound("stiffness_1", 1.0, 2.0, "N m/rad", "x", "stiffness", 0)
    with pytest.raises(ValueError, match="stiffness must be bounded as one value or on joints"):
        ids.Identification("partial", "x", (one,))
    with pytest.raises(ValueError, match="names no plant parameter"):
        ids.Identification("gain", "x", (ids.Bound("kp_1", 1.0, 2.0, "V/rad", "x"),))
    with pytest.raises(ValueError, match="memory='no such' is not one of"):
        ids.Identification("m", "x", ids.IDENTIFICATIONS["friction"].effects, memory="no such")
    with pytest.raises(ValueError, match=r"identification='nope' must be one of \['friction'"):
        ids.parameters(name="nope")


def test_the_plant_of_an_alternative_sets_exactly_its_effects() -> None:
    bounds = ids.parameters(name="compliance")
    values = cal.physical(np.linspace(0.0, 1.0, len(bounds)), bounds)
    plant = cal.plant_of(values, bounds)
    assert plant == {
        "base": "literature",
        "joint_coulomb": [values[f"joint_coulomb_{j}"] for j in (1, 2, 3)],
        "stiffness": [values["stiffness_1"], values["stiffness_2"], values["stiffness_3"]],
        "damping": values["damping"],
        "brush_drop": values["brush_drop"],
        "load_loss": values["load_loss"],
    }
    assert plant["joint_coulomb"][0] == 0.0  # u = 0: the low bound
    _, loaded = load_plant(plant)
    _, base = load_plant("literature")
    np.testing.assert_allclose(loaded["damping"], [values["damping"]] * 3)
    np.testing.assert_array_equal(loaded["stribeck_speed"], base["stribeck_speed"])  # not free
    np.testing.assert_allclose(loaded["stiffness"], plant["stiffness"])


def test_a_fitted_alternative_is_written_and_read_back(tmp_path) -> None:
    fit = _fit("presliding")
    doc = cal.preset_document(fit)
    assert doc["name"] == "paper-presliding"
    assert doc["identification"]["free_parameters"] == [b.name for b in fit.bounds]
    assert "within [3, 10] N m/rad (motor)" in doc["parameters"]["lugre_sigma0"]["source"]
    path = _write(tmp_path, doc)
    load_plant(path)  # a valid plant file
    got = read_identified(path)
    assert got.name == "presliding" and got.plant == str(path) and got.cost == 0.02
    for b in fit.bounds:  # the gains come back as the file rounds them (4 digits)
        want = float(f"{fit.values[b.name]:.4g}") if b.parameter is None else fit.values[b.name]
        assert got.values[b.name] == pytest.approx(want, rel=1e-12), b.name
    fit.sensitivity["tanh Coulomb instead of LuGre"] = fit.sensitivity["no thermal drift"] = fit.rms
    report = cal.report_markdown(fit)
    assert "| **tanh Coulomb instead of LuGre** | 1.700 (+0.0%)" in report
    assert "| no thermal drift | 1.700" in report and "In bold: the change that removes" in report


def test_the_shipped_preset_is_the_presliding_identification_and_fits_table1() -> None:
    doc = json.loads(preset_path("paper").read_text())
    got = read_identified("paper")
    assert got.name == "presliding" and got.plant == "paper"
    assert got.values["lugre_sigma0"] == doc["parameters"]["lugre_sigma0"]["value"]
    assert got.values["joint_coulomb_2"] == doc["parameters"]["joint_coulomb"]["value"][1]
    assert got.values["kp_3"] == doc["gains"]["kp"][2]
    want = [(doc["fit"]["rms"][k][j] - t[j]) / t[j] for k, t in cal.TARGETS.items()
            for j in range(3)]  # fmt: skip
    assert got.residuals == pytest.approx(want)
    assert max(abs(r) for r in want) < 0.15 and got.fits_table1 and got.in_bounds


def test_the_shipped_default_is_the_criterions_choice_among_the_maps_plants() -> None:
    items = [read_identified(p) for p in default_plants()]
    names = sorted(i.name for i in items)
    assert names == sorted(["presliding", "friction", "link-friction", "compliance", "thermal"])
    chosen = choose_default(items)
    # the criterion, by hand: the lowest cost of those within ±15 % on all six, in bounds
    fitting = [i for i in items if max(abs(r) for r in i.residuals) <= 0.15 and i.in_bounds]
    assert chosen.plant == "paper" and chosen.cost == min(i.cost for i in fitting)


@pytest.mark.parametrize(
    ("change", "message"),
    [
        (lambda d: d.pop("fit"), "needs its 'fit' and 'gains' entries"),
        (lambda d: d["fit"]["rms"].update(ff=[1.0, 2.0]), r"fit.rms.ff=\[1.0, 2.0\] must be 3"),
        (lambda d: d["fit"].update(cost=True), "fit.cost=True must be a finite number"),
        (lambda d: d["fit"].update(cost="0.1"), "fit.cost='0.1' must be a finite number"),
        (lambda d: d["identification"].update(name="x"), "identification=.* must name one of"),
    ],
)
def test_a_malformed_fit_is_refused_naming_the_field(tmp_path, change, message) -> None:
    doc = cal.preset_document(_fit("compliance"))
    change(doc)
    with pytest.raises(ValueError, match=message):
        read_identified(_write(tmp_path, doc))


def _item(name: str, cost: float, rms_scale: float = 1.0, kp: float = 100.0) -> Identified:
    values = {b.name: (b.low + b.high) / 2 for b in ids.parameters(name=name)}
    values["kp_1"] = kp
    rms = {k: [v * rms_scale for v in t] for k, t in cal.TARGETS.items()}
    return Identified(name, f"{name}.json", values, cost, rms)


def test_the_default_is_the_lowest_cost_that_fits_table1_in_bounds() -> None:
    best = _item("friction", 0.05)
    outside = _item("presliding", 0.01, rms_scale=1.2)  # every error 20 % high
    unbounded = _item("compliance", 0.02, kp=900.0)  # a gain above its 800 V/rad bound
    assert not outside.fits_table1 and not unbounded.in_bounds
    assert _item("amplifier", 0.03, rms_scale=1.14).fits_table1
    assert choose_default([outside, best, unbounded]) is best
    assert choose_default([best, _item("amplifier", 0.03, 1.14)]).name == "amplifier"
    with pytest.raises(ValueError, match="no identification fits Table 1"):
        choose_default([outside, unbounded])


def test_the_identifications_table_has_every_column_asked_for(tmp_path) -> None:
    items = [_item("friction", 0.05), _item("compliance", 0.02)]
    table = identifications_table(items)
    table.write(tmp_path / "identifications")
    with (tmp_path / "identifications.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [r["name"] for r in rows] == ["friction", "compliance"]
    assert rows[0]["stiffness_1"] == "" and rows[1]["joint_coulomb_1"] == "5"
    assert float(rows[1]["stiffness_1"]) == pytest.approx((3000.0 + 6700.0) / 2)
    assert rows[1]["free_parameters"].split() == [b.name for b in ids.parameters(name="compliance")]
    assert [float(rows[0][f"ff_{j}"]) for j in (1, 2, 3)] == list(cal.TARGETS["ff"])
    assert float(rows[0]["ct_3"]) == cal.TARGETS["ct"][2] and rows[0]["within_15pct"] == "yes"
    assert float(rows[1]["cost"]) == 0.02


def test_claims_per_identification_and_which_ones_table1_determines() -> None:
    labels = [r.spec.label.split("~")[1] for r in _records(False)]
    members = {n: [(label, f"{n}~{label}") for label in labels] for n in ("a", "b")}
    series = member_series(_records(False) + _records(True), members)
    checked = {n: claims(s) for n, s in series.items()}
    same = determined(checked)
    flipped = [c.claim for c, s in zip(checked["a"], same, strict=True) if not s]
    assert flipped == [c.claim for c in checked["b"] if not c.holds]  # a holds every claim
    assert determined({"a": checked["a"]}) == [True] * len(checked["a"])
    rows = claims_long(checked).rows
    assert len(rows) == 2 * len(checked["a"])
    assert rows[0][:4] == [checked["a"][0].claim, checked["a"][0].source, "a", "yes"]


def test_table2_per_identification_beside_the_paper() -> None:
    table = table2_rows({"one": paper_run()})
    first = table.rows[0]
    assert first[0] == "mb Initial" and table.header[2] == "one"
    x, y, z, avg = paper.TABLE2[("mb", "first")]
    assert first[1] == f"{x:.2f} / {y:.2f} / {z:.2f} / {avg:.2f}"
    assert first[2] == f"{x:.2f} / {y:.2f} / {z:.2f} / {(x + y + z) / 3:.2f}"
    assert len(table.rows) == 6


def test_the_command_checks_its_plants_and_output_before_any_run(tmp_path, capsys) -> None:
    assert main([str(tmp_path / "missing.json"), "--out", str(tmp_path / "o")]) == 2
    assert "crs-gym identifiability: error:" in capsys.readouterr().err
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["paper", "--quick", "--out", str(blocker / "o")]) == 2
    assert "crs-gym identifiability: error:" in capsys.readouterr().err
    assert not list(tmp_path.glob("o*"))


@pytest.mark.slow
def test_a_small_map_runs_end_to_end(tmp_path: Path) -> None:
    alternative = _write(tmp_path, cal.preset_document(_fit("compliance", 0.5)), "c.json")
    items = [read_identified("paper"), read_identified(alternative)]
    small = Settings(cycles=2, fixed_cycles=1, seeds=(0,), babble_points=100)
    checked = run_identifiability(items, small, tmp_path / "map", workers=2)
    assert set(checked) == {"presliding", "compliance"}
    out = tmp_path / "map"
    with (out / "claims.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == 2 * len(checked["presliding"])
    assert {r["identification"] for r in rows} == {"presliding", "compliance"}
    for name in ("claims.png", "curves.png"):
        assert (out / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "It selects `" in (out / "identifiability.md").read_text()
    plants = {json.dumps(json.loads(p.read_text())["description"]["env_kwargs"]["plant"])
              for p in (out / "runs").glob("*.json")}  # fmt: skip
    assert plants == {'"paper"', json.dumps(str(alternative))}


def test_the_summary_leaves_out_what_does_not_fit_table1() -> None:
    labels = [r.spec.label.split("~")[1] for r in _records(False)]
    members = {n: [(label, f"{n}~{label}") for label in labels] for n in ("a", "b")}
    series = member_series(_records(False) + _records(True), members)
    by = {n: claims(s) for n, s in series.items()}
    checked = {"friction": by["a"], "compliance": by["b"], "presliding": by["a"]}
    items = [_item("friction", 0.05), _item("compliance", 0.01, rms_scale=1.3),
             _item("presliding", 0.04)]  # fmt: skip
    text = summary_markdown(items, checked)
    assert "It selects `presliding` (cost 0.0400)" in text  # compliance is cheaper, outside
    assert "so left out of what follows: compliance." in text
    n = len(by["a"])
    assert f"(Table 1 determines them, on these plants: friction, presliding): {n} of {n}." in text
    assert "Table 1 leaves them open): 0." in text


def test_a_fit_can_start_at_an_earlier_identification() -> None:
    doc = json.loads(preset_path("paper").read_text())
    bounds = ids.parameters(name="amplifier")
    start = cal.physical(cal.start_point("paper", bounds), bounds)
    assert [start[f"joint_coulomb_{j}"] for j in (1, 2, 3)] == pytest.approx(
        doc["parameters"]["joint_coulomb"]["value"]
    )
    assert [start[f"kp_{j}"] for j in (1, 2, 3)] == pytest.approx(doc["gains"]["kp"])
    assert start["gain_error_2"] == pytest.approx(doc["parameters"]["gain_error"]["value"][1])
    soft = ids.parameters(name="compliance")  # paper's 10000 N m/rad is above the bound: clipped
    assert cal.physical(cal.start_point("paper", soft), soft)["stiffness_1"] == 6700.0
    with pytest.raises(ValueError, match="start='literature' needs a gains entry"):
        cal.start_point("literature", bounds)
    with pytest.raises(ValueError, match=r"sigma=0 must be in \(0, 1\]"):
        cal.calibrate(generations=1, sigma=0)
