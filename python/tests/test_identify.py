"""flexlink.identify / flexlink.excite: the round trip from an experiment on the Quanser
scenario back to its parameters, from a DataFrame and from a path, and bad input as
ValueError naming the key or column."""

import os

import pytest

import flexlink

ROOT = os.path.join(os.path.dirname(__file__), "..", "..")
QUANSER = os.path.join(ROOT, "scenarios", "quanser_rfl.toml")


def test_an_experiment_is_identified_back_from_a_dataframe_and_a_path(tmp_path):
    scn = flexlink.Scenario.from_toml(QUANSER)
    log = flexlink.excite(scn, signal="prbs", duration_s=10, closed_loop_kp=5, band_hz=(0.1, 10))
    assert list(log.columns) == ["t", "excitation", "u", "encoder", "strain"]
    start = scn.set("plant.beam.ei", 0.14).set("plant.damping_ratio", 0.015)
    keys = ["plant.beam.ei", "plant.damping_ratio"]
    res = flexlink.identify(log, scenario=start, fit=keys)
    assert res.converged and res.identifiable
    for k, truth in zip(keys, [0.1864, 0.02]):
        lo, hi = res.ci95[k]
        assert abs(res.estimates[k] - truth) < 3 * res.std_errors[k], (k, res.estimates[k])
        assert lo < res.estimates[k] < hi
    assert len(res.correlation) == 2 and res.fit_percent["encoder"] > 90
    # The identified scenario is a Scenario, and its TOML says where it came from.
    assert "flexlink identify" in res.to_toml()
    assert abs(res.scenario.run().metrics["settling_time_s"] - scn.run().metrics["settling_time_s"]) < 0.05
    path = tmp_path / "log.csv"
    log.to_csv(path, index=False)
    again = flexlink.identify(str(path), scenario=start, fit=",".join(keys), validate=path)
    assert again.estimates == pytest.approx(res.estimates, rel=1e-9)
    assert again.validation_fit_percent["strain"] == pytest.approx(again.fit_percent["strain"], abs=1e-6)


def test_bad_input_is_a_value_error_naming_it(tmp_path):
    scn = flexlink.Scenario.from_toml(QUANSER)
    log = {"t": [0.0, 0.002, 0.004, 0.006], "u": [0.0, 1.0, 1.0, 1.0],
           "encoder": [0.0, 0.0, 0.0015, 0.003], "strain": [0.0, 0.0, 0.001, 0.002]}
    with pytest.raises(ValueError, match="plant.nonsense"):
        flexlink.identify(log, scenario=scn, fit=["plant.nonsense"])
    with pytest.raises(ValueError, match="fit=: names no key"):
        flexlink.identify(log, scenario=scn, fit=[])
    with pytest.raises(ValueError, match="no column `strain`"):
        flexlink.identify({k: v for k, v in log.items() if k != "strain"}, scenario=scn,
                          fit=["plant.damping_ratio"])
    with pytest.raises(ValueError, match="time must increase"):
        flexlink.identify(dict(log, t=[0.0, 0.002, 0.001, 0.003]), scenario=scn,
                          fit=["plant.damping_ratio"])
    with pytest.raises(ValueError, match="amplitude=: "):
        flexlink.excite(scn, amplitude=50.0)
    with pytest.raises(TypeError):
        flexlink.identify(42, scenario=scn, fit=["plant.damping_ratio"])
    with pytest.raises(ValueError, match="criterion=: "):
        flexlink.identify(log, scenario=scn, fit=["plant.damping_ratio"], criterion="pem")
    with pytest.raises(ValueError, match="horizon=: "):
        flexlink.identify(log, scenario=scn, fit=["plant.damping_ratio"], horizon=5)


def test_prediction_error_fits_through_the_filter():
    # A closed-loop experiment (the loop on the encoder feeds the noise back into u).
    scn = flexlink.Scenario.from_toml(QUANSER)
    log = flexlink.excite(scn, signal="prbs", duration_s=6, closed_loop_kp=5, band_hz=(0.1, 10))
    start = scn.set("plant.beam.ei", 0.16)
    res = flexlink.identify(log, scenario=start, fit=["plant.beam.ei"],
                            criterion="prediction-error", horizon=5)
    assert (res.criterion, res.horizon) == ("prediction-error", 5)
    assert res.converged
    assert abs(res.estimates["plant.beam.ei"] - 0.1864) < 3 * res.std_errors["plant.beam.ei"]
    assert "prediction error, 5 sample(s) ahead" in res.to_toml()
    plain = flexlink.identify(log, scenario=start, fit=["plant.beam.ei"], validate=log)
    assert (plain.criterion, plain.horizon) == ("output-error", None)
    # The series behind the fit, as fit.csv has them.
    df = plain.to_pandas()
    assert list(df.columns) == ["t", "encoder", "encoder_model", "strain", "strain_model"]
    assert len(df) == len(log)
    assert list(plain.to_pandas(validation=True).columns) == list(df.columns)
    with pytest.raises(ValueError, match="validation=True"):
        res.to_pandas(validation=True)
    # Where the residual's power lies, as identify.json has it: the bands hold all of it.
    bands = plain.residual_bands(validation=True)
    for ch in ("encoder", "strain"):
        for key in ("residual_percent", "measured_percent"):
            assert sum(b[key] for b in bands[ch]) == pytest.approx(100.0)
    assert bands["strain"][-1]["hi_hz"] is None
    spec = plain.spectrum("strain")
    assert spec["frequency_hz"][0] == 0.0 and len(spec["residual"]) == len(spec["measured"])
    with pytest.raises(ValueError, match="channel `tip`"):
        plain.spectrum("tip")
