"""The Python module against the command line: same heights, same errors, arrays of the
expected shapes, and the same numbers from simulate_many on any thread count."""
import json
import os
import subprocess

import numpy as np
import pytest

import ringjump

RINGJUMP = os.environ.get("RINGJUMP_BIN", "build/ringjump")


def cli(*args):
    return json.loads(subprocess.run([RINGJUMP, *args], check=True, capture_output=True,
                                     text=True).stdout)


def test_simulate_gives_the_command_lines_height():
    ours = ringjump.simulate("dish", level=3)
    theirs = cli("simulate", "--shape", "dish", "--level", "3", "--json")
    assert ours["apex_height_m"] == theirs["apex_height_m"]
    assert ours["conversion"] == theirs["conversion"]


def test_constants_and_errors_are_those_of_the_command_line():
    ours = ringjump.simulate("cap", level=1, b_bend=3e-5)
    theirs = cli("simulate", "--shape", "cap", "--level", "1", "--b-bend", "3e-5", "--json")
    assert ours["apex_height_m"] == theirs["apex_height_m"]
    with pytest.raises(ValueError, match="unknown shape 'bowl'"):
        ringjump.simulate("bowl")
    with pytest.raises(ValueError, match="level 4"):
        ringjump.simulate("dish", level=4)
    with pytest.raises(ValueError, match="unknown constant 'stiffness'"):
        ringjump.simulate("dish", stiffness=1.0)
    with pytest.raises(ringjump.InputError):
        ringjump.simulate(np.zeros((3, 2)))


def test_a_ring_of_ones_own_by_keywords_as_on_the_command_line(tmp_path):
    # Issue 17: diameter=, mass=, ... are --diameter, --mass, ...; ring= is --ring.
    args = dict(level=1, particles=32, dt=4e-5)
    ours = ringjump.simulate("dish", diameter=0.15, mass=0.0069, **args)
    theirs = cli("simulate", "--shape", "dish", "--level", "1", "--particles", "32", "--dt", "4e-5",
                 "--diameter", "0.15", "--mass", "0.0069", "--json")
    assert ours["apex_height_m"] == theirs["apex_height_m"]
    assert ringjump.simulate("dish", ring="paper", **args)["apex_height_m"] == \
        ringjump.simulate("dish", **args)["apex_height_m"]
    as_dict = ringjump.simulate("dish", ring={"diameter_m": 0.15, "mass_kg": 0.0069}, **args)
    assert as_dict["apex_height_m"] == ours["apex_height_m"]
    steel = ringjump.simulate("dish", youngs_modulus=2e11, width=0.012, thickness=1.5e-4, **args)
    assert steel["apex_height_m"] != ours["apex_height_m"]
    with pytest.raises(ringjump.InputError, match="thickness_m"):
        ringjump.simulate("dish", youngs_modulus=2e11, width=0.012)
    with pytest.raises(ringjump.InputError, match="out of range"):
        ringjump.simulate("dish", diameter=150)
    with pytest.raises(ringjump.InputError, match="not a number"):
        ringjump.simulate("dish", mass="5 g")


def test_a_non_uniform_ring_and_self_contact_by_keywords():
    # Issue 17: segments= and payloads= are --segment and --payload; self_contact=False is
    # --no-self-contact.
    args = dict(level=1, particles=32, dt=4e-5)
    ours = ringjump.simulate("dish", segments=[{"from": 0.45, "to": 0.55, "rigidity_factor": 4}],
                             payloads=[{"at": 0.5, "mass_kg": 0.002}], **args)
    theirs = cli("simulate", "--shape", "dish", "--level", "1", "--particles", "32", "--dt", "4e-5",
                 "--segment", "0.45:0.55:4:1", "--payload", "0.5:0.002", "--json")
    assert ours["apex_height_m"] == theirs["apex_height_m"]
    assert not ours["uniform_ring"] and abs(ours["ring_mass_kg"] - 0.0066) < 1e-12
    named = ringjump.simulate("dish", ring="ring-paper-servo-battery", **args)
    assert named["apex_height_m"] == ours["apex_height_m"]
    with pytest.raises(ringjump.InputError, match="overlap"):
        ringjump.simulate("dish", segments=[{"from": 0.1, "to": 0.3}, {"from": 0.2, "to": 0.4}], **args)
    with pytest.raises(ringjump.InputError, match=r"payloads\[0\]: missing key .mass_kg."):
        ringjump.simulate("dish", payloads=[{"at": 0.5}], **args)
    plain = ringjump.simulate("dish", **args)
    assert ringjump.simulate("dish", self_contact=False, **args)["apex_height_m"] == plain["apex_height_m"]
    many = ringjump.simulate_many([dict(shape="dish", self_contact=False, **args),
                                   dict(shape="dish", payloads=[{"at": 0.5, "mass_kg": 0.002}],
                                        segments=[{"from": 0.45, "to": 0.55, "rigidity_factor": 4}], **args)])
    assert many[0]["apex_height_m"] == plain["apex_height_m"]
    assert many[1]["apex_height_m"] == ours["apex_height_m"]


def test_calibrate_takes_the_ring_of_a_json_data_file(tmp_path):
    # Issue 17: the ring a data file was measured on reaches the fit.
    ring = {"preset": "paper", "payloads": [{"at": 0.5, "mass_kg": 0.002}]}
    path = tmp_path / "data.json"
    path.write_text(json.dumps({"ring": ring, "measurements": [
        {"shape": "dish", "level": 1, "height_mm": 250}, {"shape": "cap", "level": 1, "height_mm": 240}]}))
    fit = ringjump.calibrate(str(path), params=["b_bend"], max_iterations=0, particles=32, dt=4e-5)
    same = ringjump.simulate("dish", level=1, particles=32, dt=4e-5, ring=ring)
    assert fit["simulated_m"][0] == same["apex_height_m"]
    bare = ringjump.calibrate(str(path), params=["b_bend"], max_iterations=0, particles=32, dt=4e-5,
                              ring={"payloads": []})
    assert bare["simulated_m"][0] == ringjump.simulate("dish", level=1, particles=32, dt=4e-5)["apex_height_m"]


def test_recording_gives_time_series_and_frames():
    r = ringjump.simulate("cup", level=1, particles=32, dt=2e-5, record=True)
    series = r["series"]
    n = len(series["time_s"])
    assert n > 10 and all(len(v) == n for v in series.values())
    assert r["frames_m"].shape[1:] == (32, 2)
    assert abs(series["cog_height_m"].max() - r["apex_height_m"]) < 1e-3


def test_a_built_shape_simulates_as_coordinates():
    s = ringjump.shape({"basis": "fourier", "cosines": [-1, 0.2], "sines": [0, 0]}, level=2)
    assert s["valid"] and s["problems"] == ""
    assert s["coordinates_m"].shape == (64, 2)
    r = ringjump.simulate(s["coordinates_m"])
    assert r["took_off"] and r["apex_height_m"] > 0.5
    bad = ringjump.shape({"basis": "fourier", "cosines": [-1], "sines": [0]}, energy=1.0)
    assert not bad["valid"] and bad["problems"]


def test_simulate_many_is_the_same_on_one_and_two_threads():
    scenes = [{"shape": s, "level": 1, "particles": 32, "dt": 2e-5} for s in ("cap", "cup", "peanut", "dish")]
    one = ringjump.simulate_many(scenes, threads=1)
    two = ringjump.simulate_many(scenes, threads=2)
    assert [r["apex_height_m"] for r in one] == [r["apex_height_m"] for r in two]
    assert [r["apex_height_m"] for r in one] == [ringjump.simulate(**s)["apex_height_m"] for s in scenes]


def test_optimize_runs_a_problem_with_overrides():
    r = ringjump.optimize("optimize-level1", evals=20, starts=1, algorithm="none", local="bobyqa")
    assert r["evaluations"] <= 20
    assert r["best_score"] >= ringjump.simulate("oval", level=1)["apex_height_m"]
    with pytest.raises(ValueError, match="unknown option 'budget'"):
        ringjump.optimize(budget=3)


def test_calibrate_refuses_bad_data(tmp_path):
    path = tmp_path / "data.csv"
    path.write_text("shape,level\ndish,3\n")
    with pytest.raises(ValueError, match="no column 'height_mm'"):
        ringjump.calibrate(str(path))


def test_everything_public_has_a_docstring():
    for name in ("simulate", "simulate_many", "shape", "optimize", "calibrate"):
        assert len(getattr(ringjump, name).__doc__) > 100


def test_simulate_many_raises_input_error_for_nan_coordinates_not_an_abort():
    good = ringjump.shape({"basis": "fourier", "cosines": [-1], "sines": [0]}, level=1, particles=32)
    coordinates = good["coordinates_m"].copy()
    coordinates[5, 0] = np.nan
    infinite = good["coordinates_m"].copy()
    infinite[2, 1] = np.inf
    scenes = [{"shape": good["coordinates_m"], "dt": 2e-5}, {"shape": coordinates}]
    with pytest.raises(ringjump.InputError, match=r"scenes\[1\]: .*particle 5 .*not a finite number"):
        ringjump.simulate_many(scenes, threads=2)
    with pytest.raises(ringjump.InputError, match="particle 2"):
        ringjump.simulate_many([{"shape": infinite}])
    with pytest.raises(ringjump.InputError, match="not a finite number"):
        ringjump.simulate(coordinates)
    # Errors found inside the parallel loop (by the run's own checks) are raised after it too,
    # naming the scene: a step count above the limit.
    with pytest.raises(ringjump.InputError, match=r"scenes\[0\]: .*limit of 5e\+07 steps"):
        ringjump.simulate_many([{"shape": "oval", "level": 1, "dt": 1e-12}], threads=2)
    with pytest.raises(ringjump.InputError, match=r"scenes\[0\]\.level"):
        ringjump.simulate_many([{"shape": "oval", "level": "three"}])
    # A thread count far beyond the machine is capped, not a crash.
    assert len(ringjump.simulate_many([{"shape": "oval", "level": 1, "particles": 32, "dt": 2e-5}],
                                      threads=100000)) == 1


def test_bad_profiles_are_input_errors():
    with pytest.raises(ringjump.InputError, match="shape.bumps\\[0\\].at"):
        ringjump.shape({"basis": "bumps", "bumps": [{"at": 2, "width": 0.05, "height": -1}]})
    with pytest.raises(ringjump.InputError, match="unknown key"):
        ringjump.shape({"basis": "fourier", "cosines": [-1], "sines": [0], "cosine": [1]})


def test_traced_outlines_resample_as_the_command_line(tmp_path):
    # The trace: an ellipse, 200 points at even angles, in mm, clockwise.
    t = -np.linspace(0, 2 * np.pi, 200, endpoint=False)
    trace_mm = np.column_stack([57.5 * np.cos(t), 42.6 * np.sin(t)])
    path = tmp_path / "trace.csv"
    np.savetxt(path, trace_mm, delimiter=",", header="x,y", comments="")
    ours = ringjump.simulate(str(path), resample=True, units="mm", smooth=5e-4)
    theirs = cli("simulate", "--shape", str(path), "--resample", "--units", "mm", "--smooth", "5e-4", "--json")
    assert ours["apex_height_m"] == theirs["apex_height_m"]
    assert ours["resample"] == theirs["resample"]
    assert ours["resample"]["direction"] == "clockwise, turned round"
    # The same outline as an array in metres, counterclockwise: the same particles to rounding.
    ccw = np.vstack([trace_mm[:1], trace_mm[:0:-1]]) * 1e-3  # the first point kept first
    array = ringjump.simulate(ccw, resample=True, smooth=5e-4)
    assert array["resample"]["direction"] == "counterclockwise"
    assert abs(array["apex_height_m"] - ours["apex_height_m"]) < 1e-6 * ours["apex_height_m"]
    with pytest.raises(ValueError, match="--resample"):
        ringjump.simulate(str(path), units="mm")
    with pytest.raises(ValueError, match="unknown unit 'cm'"):
        ringjump.simulate(str(path), resample=True, units="cm")
