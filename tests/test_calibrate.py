"""`forceguide calibrate`: rho of G(beta, rho) from pushes whose wrench is known (issue 11)."""
from __future__ import annotations

import csv
import json

import numpy as np
import pytest

import forceguide as fg
from conftest import arm_signed, cli_runner
from forceguide.cli import main
from test_estimator_model import MODE1, compliance_forces, mode3


def _recording(path, geometry, rho, rows=4000):
    """A robot at rest under known loads, its torques made by the compliance model with rho:
    a couple with parallel wheels, then a push with tangent ones (1 kHz)."""
    header = (["t"] + [f"steer_torque_{i}" for i in range(4)] + [f"steer_angle_{i}" for i in range(4)]
              + [f"wheel_speed_{i}" for i in range(4)] + ["fx_known", "fy_known", "tz_known"])
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        for k in range(rows):
            beta = MODE1 if k < rows // 2 else mode3(geometry)
            wrench = np.array([0.0, 0.0, 2.0]) if k < rows // 2 else np.array([10.0, 0.0, 0.0])
            if k % (rows // 2) < 100:
                wrench = np.zeros(3)  # unloaded at first: the known load starts after
            torque = arm_signed(geometry) * compliance_forces(geometry, beta, rho, wrench)
            w.writerow([k * 1e-3, *torque, *beta, *np.zeros(4), *wrench])


def test_recovers_rho_from_a_recording_under_known_loads(tmp_path, geometry):
    rec = tmp_path / "known.csv"
    _recording(rec, geometry, rho=3.0)
    out = tmp_path / "cal.toml"
    params = fg.load_config().to_params()
    params.estimator.t_dz = 0.0
    result = cli_runner().invoke(main, ["calibrate", "--recording", str(rec), "--out", str(out), "--json"])
    assert result.exit_code == 0, result.output
    fitted = json.loads(result.stdout)["rho"]
    assert fitted == pytest.approx(3.0, rel=0.03)  # the dead zone trims the smallest torques
    cfg = fg.load_config(out)
    assert cfg.estimator.rho == pytest.approx(fitted, rel=1e-3)


def test_a_recording_without_the_known_load_is_refused(tmp_path):
    rec = tmp_path / "plain.csv"
    rec.write_text("t,steer_torque_0,steer_torque_1,steer_torque_2,steer_torque_3,steer_angle_0,"
                   "steer_angle_1,steer_angle_2,steer_angle_3,wheel_speed_0,wheel_speed_1,"
                   "wheel_speed_2,wheel_speed_3\n0,0,0,0,0,0,0,0,0,0,0,0,0\n0.001,0,0,0,0,0,0,0,0,0,0,0,0\n")
    result = cli_runner().invoke(main, ["calibrate", "--recording", str(rec), "--out", str(tmp_path / "x.toml")])
    assert result.exit_code == 2 and "fx_known" in result.stderr
    assert not (tmp_path / "x.toml").exists()


def test_simulation_calibration_makes_the_simulated_couple_read_true(tmp_path):
    """Fitted on the simulator's known pushes, rho makes a couple at rest with parallel wheels
    (where the thesis's statics read half of it) read 1.0 of the simulator's ground truth, and
    a push at rest in Mode 3 (read a third) too."""
    from forceguide.calibrate import fit_rho, samples_from_simulation
    from forceguide.experiments.estimator_grid import PUSHES, STATES, measure_cell

    cfg = fg.load_config()
    params = cfg.to_params()
    result = fit_rho(samples_from_simulation(cfg), params.geometry, params.estimator.rho, "sim")
    assert 1.0 < result.rho < 4.0 and result.rms_misfit < 0.2
    (tmp_path / "c.toml").write_text(f"[estimator]\nrho = {result.rho}\n")
    calibrated = fg.load_config(tmp_path / "c.toml")
    couple = measure_cell(calibrated, STATES[0], next(p for p in PUSHES if p.name == "couple +"))
    assert couple.gain["tz"] == pytest.approx(1.0, abs=0.05)
    push = measure_cell(calibrated, STATES[6], next(p for p in PUSHES if p.name == "forward"))
    assert push.gain["fx"] == pytest.approx(1.0, abs=0.05)


def test_the_fitted_tyre_fight_makes_an_icr_change_read_no_push(tmp_path):
    """`calibrate --slew`: fitted on unloaded turns in the simulator, the law of the tyre fight
    (docs/physics.md) explains most of the rolling forces the simulator makes while the ICR
    moves, better with its build-up than without; with the fitted values the estimator-grid's
    ICR change (nobody pushing, straight -> R = 0.5 m) reads under issue 11's 2 N, which it
    does not with the fight left in (slew_mass 0, the thesis's model)."""
    from forceguide.experiments.estimator_grid import fake_wrench

    result = cli_runner().invoke(main, ["calibrate", "--slew", "--json", "--out", str(tmp_path / "c.toml")])
    assert result.exit_code == 0, result.output
    fight = json.loads(result.stdout)["slew"]
    assert fight["explained"] > 0.9 and fight["explained"] > fight["explained_static"]
    calibrated = fg.load_config(tmp_path / "c.toml")
    assert calibrated.estimator.slew_mass == pytest.approx(fight["slew_mass"], rel=1e-3)
    assert fake_wrench(calibrated)["force_rms_n"] < 2.0
    (tmp_path / "thesis.toml").write_text("[estimator]\nslew_mass = 0.0\n")
    assert fake_wrench(fg.load_config(tmp_path / "thesis.toml"))["force_rms_n"] > 2.0


def test_the_fitted_fights_make_a_push_at_speed_read_true(tmp_path):
    """`calibrate --fight`: fitted on known pushes on rolling wheels in the simulator (not the
    grid's pushes), the two fights of a push at speed (docs/physics.md: the drives' load fight,
    the DEAs' compliance steer) explain most of the rolling forces' misfit; with the fitted values
    a lateral push while rolling sideways in Mode 2 reads no couple and a lateral push in a Mode-1
    turn at R = 0.5 m reads its couple within issue 11's 10 %, which the thesis's statics (both
    0) miss (simulated ground truth: a 10 N push at the handle, true tz = 0)."""
    from forceguide.experiments import estimator_grid as eg

    result = cli_runner().invoke(main, ["calibrate", "--fight", "--json", "--out", str(tmp_path / "c.toml")])
    assert result.exit_code == 0, result.output
    fight = json.loads(result.stdout)["fight"]
    assert fight["rms_misfit"] < 0.5 * fight["rms_misfit_before"]
    calibrated = fg.load_config(tmp_path / "c.toml")
    assert calibrated.estimator.load_fight == pytest.approx(fight["load_fight"], rel=1e-3)
    (tmp_path / "thesis.toml").write_text("[estimator]\nload_fight = 0.0\ncreep_damping = 0.0\n")
    thesis = fg.load_config(tmp_path / "thesis.toml")
    states = {s.name: s for s in eg.STATES}
    pushes = {p.name: p for p in eg.PUSHES}
    for state in ("mode2 sideways", "mode1 turn R=0.5"):
        fitted = eg.measure_cell(calibrated, states[state], pushes["left"]).nrmse["tz"]
        plain = eg.measure_cell(thesis, states[state], pushes["left"]).nrmse["tz"]
        assert fitted <= 0.10 < plain, (state, fitted, plain)
