"""Every command-line input has its Python form: profile and problem dicts, data as columns, the
commands' options as keywords; and simulate_many can return each failing scene's error in its
place. Each Python form is checked against the file form it stands for."""
import json
import os
import subprocess
import sys

import numpy as np
import pytest

import ringjump

RINGJUMP = os.environ.get("RINGJUMP_BIN", "build/ringjump")
ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
PROFILE = {"basis": "fourier", "cosines": [-1, 0.2], "sines": [0, 0.1]}


def cli(*args):
    return json.loads(subprocess.run([RINGJUMP, *args], check=True, capture_output=True,
                                     text=True).stdout)


def test_a_profile_dict_jumps_as_its_shape_file(tmp_path):
    path = tmp_path / "mine.json"
    path.write_text(json.dumps({"shape": PROFILE}))
    theirs = cli("simulate", "--shape", str(path), "--level", "2", "--json")
    bare = ringjump.simulate(PROFILE, level=2)
    whole = ringjump.simulate({"shape": PROFILE, "particles": 64}, level=2)
    from_numpy = ringjump.simulate({"basis": "fourier", "cosines": np.array([-1, 0.2]),
                                    "sines": [np.float64(0), 0.1]}, level=2)
    assert bare["apex_height_m"] == theirs["apex_height_m"]
    assert whole["apex_height_m"] == theirs["apex_height_m"]
    assert from_numpy["apex_height_m"] == theirs["apex_height_m"]


def test_a_profile_dict_is_read_as_strictly_as_a_file():
    with pytest.raises(ringjump.InputError, match="cosine: unknown key|unknown key"):
        ringjump.simulate({"basis": "fourier", "cosine": [-1], "sines": [0]})
    with pytest.raises(ringjump.InputError, match="not JSON"):
        ringjump.simulate({"basis": "fourier", "cosines": [object()], "sines": [0]})


def test_simulate_many_returns_each_failure_in_its_place():
    scenes = [{"shape": "dish", "level": 1}, {"shape": "bowl"}, {"shape": "cap", "level": 1},
              {"shape": "dish", "b_bend": "soft"}, "not a dict"]
    out = ringjump.simulate_many(scenes, errors="return")
    assert len(out) == 5
    assert out[0]["apex_height_m"] == ringjump.simulate("dish", level=1)["apex_height_m"]
    assert out[2]["apex_height_m"] == ringjump.simulate("cap", level=1)["apex_height_m"]
    assert out[1]["scene"] == 1 and out[1]["error"] == "InputError"
    assert "scenes[1]" in out[1]["message"] and "unknown shape 'bowl'" in out[1]["message"]
    assert out[3]["scene"] == 3 and out[3]["error"] == "InputError"
    assert out[4]["scene"] == 4 and "expected a dict" in out[4]["message"]
    with pytest.raises(ringjump.InputError, match=r"scenes\[1\]"):
        ringjump.simulate_many(scenes)
    with pytest.raises(ringjump.InputError, match="errors 'ignore'"):
        ringjump.simulate_many(scenes, errors="ignore")


def test_optimize_takes_the_problem_as_a_dict():
    with open(os.path.join(ROOT, "problems", "optimize-level1.json"), encoding="utf-8") as f:
        problem = json.load(f)
    by_name = ringjump.optimize("optimize-level1", evals=20, starts=1, threads=1)
    by_dict = ringjump.optimize(problem, evals=20, starts=1, threads=1)
    assert by_dict["best_score"] == by_name["best_score"]
    assert by_dict["best_parameters"] == by_name["best_parameters"]
    with pytest.raises(ringjump.InputError, match="unknown option 'budget'"):
        ringjump.optimize(problem, budget=10)
    with pytest.raises(ringjump.InputError, match="time_limit"):
        ringjump.optimize(problem, time_limit=-1)


def test_optimize_saves_and_resumes_a_checkpoint(tmp_path):
    checkpoint = str(tmp_path / "run.ckpt")
    first = ringjump.optimize("optimize-level1", evals=20, starts=1, threads=1, checkpoint=checkpoint)
    assert os.path.exists(checkpoint) and first["new_evaluations"] == first["evaluations"]
    again = ringjump.optimize("optimize-level1", evals=20, starts=1, threads=1, checkpoint=checkpoint)
    assert again["best_score"] == first["best_score"] and again["new_evaluations"] == 0


def test_calibrate_takes_columns_as_it_takes_a_file(tmp_path):
    columns = {"shape": ["dish", "cap"], "level": [1, 3], "height_mm": [560.0, 470.0],
               "sigma_mm": [20, None]}
    path = tmp_path / "mine.csv"
    path.write_text("shape,level,height_mm,sigma_mm\ndish,1,560,20\ncap,3,470,\n")
    options = {"params": ["b_bend"], "max_iterations": 2, "threads": 1}
    from_file = ringjump.calibrate(data=str(path), **options)
    from_columns = ringjump.calibrate(data=columns, **options)
    from_numpy = ringjump.calibrate(data={"shape": np.array(["dish", "cap"]),
                                          "level": np.array([1, 3]),
                                          "height_mm": np.array([560.0, 470.0]),
                                          "sigma_mm": np.array([20.0, np.nan])}, **options)
    assert from_columns["fitted"] == from_file["fitted"]
    assert from_numpy["fitted"] == from_file["fitted"]
    assert from_columns["simulated_m"] == from_file["simulated_m"]


def test_calibrate_refuses_bad_columns_as_it_refuses_a_bad_file():
    with pytest.raises(ringjump.InputError, match="column level has 1 values"):
        ringjump.calibrate(data={"shape": ["dish", "cap"], "level": [1], "height_mm": [560, 470]})
    with pytest.raises(ringjump.InputError, match=r"line 2 row 0\):3: the measured height must be positive"):
        ringjump.calibrate(data={"shape": ["dish", "cap"], "level": [1, 3], "height_mm": [560, -4]})
    with pytest.raises(ringjump.InputError, match="particles 2"):
        ringjump.calibrate(particles=2)


def test_calibrate_takes_priors_and_reports_the_fit_as_the_command_line_does():
    data = {"shape": ["dish", "dish", "dish"], "level": [1, 2, 3], "height_mm": [570, 920, 1180]}
    options = {"max_iterations": 3, "threads": 1, "particles": 32, "dt": 2e-5}
    fit = ringjump.calibrate(data=data, params=["b_bend", "b_ground"], priors={"b_ground": 0.5}, **options)
    assert set(fit["at_bound"]) == {"b_bend", "b_ground"}
    assert fit["dof"] == 3 - 2 and fit["chi2_per_dof"] == fit["chi2"] / fit["dof"]
    assert fit["chi2_prior"] >= 0 and fit["termination_type"] in ("CONVERGENCE", "NO_CONVERGENCE")
    with pytest.raises(ringjump.InputError, match="prior on k_bend: not a fitted parameter"):
        ringjump.calibrate(data=data, params=["b_bend"], priors={"k_bend": 1.0}, **options)


def test_sensitivity_takes_a_study_as_a_dict_and_gives_the_command_lines_analysis(tmp_path):
    study = {"shape": "dish", "level": 1, "method": "sweep", "points": 3,
             "parameters": [{"name": "b_bend", "lower": 1e-5, "upper": 4e-5}]}
    path = tmp_path / "study-mine.json"
    path.write_text(json.dumps(study))
    ours = ringjump.sensitivity(study, threads=2)
    theirs = cli("sensitivity", "--study", str(path), "--results", str(tmp_path / "out"), "--json", "--quiet")
    assert ours["sweeps"] == theirs["sweeps"]
    assert ours["X"].shape == (3, 1) and np.allclose(ours["X"][:, 0], [1e-5, 2.5e-5, 4e-5], rtol=1e-12)
    assert list(ours["Y"]) == [h for h in theirs["sweeps"][0]["apex_height_m"]]
    with pytest.raises(ringjump.InputError, match="unknown key"):
        ringjump.sensitivity({**study, "pointz": 3})


def test_optimize_writes_its_best_shape_and_trace_as_the_command_does(tmp_path):
    out, trace = tmp_path / "best.json", tmp_path / "trace.csv"
    r = ringjump.optimize("optimize-level1", evals=20, starts=1, threads=1, out=str(out), trace=str(trace))
    again = cli("simulate", "--shape", str(out), "--json")
    assert again["apex_height_m"] == r["outcome"]["apex_height_m"]
    assert r["height_over_dish"] == r["outcome"]["apex_height_m"] / r["dish"]["apex_height_m"]
    rows = trace.read_text().splitlines()
    assert rows[0].startswith("start,evaluation,score") and len(rows) == 1 + r["evaluations"]
    with pytest.raises(ringjump.OutputError, match="is a folder"):  # checked before the search
        ringjump.optimize("optimize-level1", evals=20, starts=1, out=str(tmp_path))


FIT = {"constants": {"b_bend": 4e-5}, "shapes": {"dish": {"width": 0.06}},
       "posterior": {"parameters": ["b_bend", "dish.width"],
                     "covariance_log": [[0.09, 0.01], [0.01, 0.004]]}}


def test_a_constants_file_gives_the_command_lines_heights(tmp_path):
    path = tmp_path / "fit.json"
    path.write_text(json.dumps(FIT))
    scene = ["--shape", "dish", "--level", "1", "--particles", "32", "--dt", "4e-5"]
    theirs = cli("simulate", *scene, "--constants", str(path), "--json")
    ours = ringjump.simulate("dish", level=1, particles=32, dt=4e-5, constants=str(path))
    assert ours["apex_height_m"] == theirs["apex_height_m"]
    # A keyword wins over the file, as a flag does.
    flagged = cli("simulate", *scene, "--constants", str(path), "--b-bend", "2e-5", "--json")
    assert ringjump.simulate("dish", level=1, particles=32, dt=4e-5, constants=str(path),
                             b_bend=2e-5)["apex_height_m"] == flagged["apex_height_m"]
    many = ringjump.simulate_many([{"shape": "dish", "level": 1, "particles": 32, "dt": 4e-5,
                                    "constants": str(path)}])
    assert many[0]["apex_height_m"] == theirs["apex_height_m"]
    with pytest.raises(ringjump.InputError, match="unknown constant"):
        (tmp_path / "bad.json").write_text('{"constants": {"b_bnd": 1}}')
        ringjump.simulate("dish", constants=str(tmp_path / "bad.json"))


def test_predict_gives_the_command_lines_numbers_on_any_thread_count(tmp_path):
    path = tmp_path / "fit.json"
    path.write_text(json.dumps(FIT))
    theirs = cli("predict", "--shape", "dish", "--level", "1", "--particles", "32", "--dt", "4e-5",
                 "--constants", str(path), "--samples", "6", "--seed", "4", "--quantile", "0.2",
                 "--json")
    one = ringjump.predict("dish", level=1, particles=32, dt=4e-5, constants=str(path), samples=6,
                           seed=4, quantile=0.2, threads=1)
    two = ringjump.predict("dish", level=1, particles=32, dt=4e-5, constants=str(path), samples=6,
                           seed=4, quantile=0.2, threads=2)
    for key in ("nominal_m", "mean_m", "std_m", "q05_m", "q50_m", "q95_m", "quantile_m", "apex_m"):
        assert one[key] == theirs[key] == two[key], key


def test_a_fit_saved_from_python_reads_back_as_the_command_lines(tmp_path):
    path = tmp_path / "fit.json"
    data = {"shape": ["dish", "cap"], "level": [1, 1], "height_mm": [560, 280]}
    fit = ringjump.calibrate(data, params=["b_bend", "dish.width"], particles=32, dt=4e-5,
                             max_iterations=2, save=str(path))
    saved = json.loads(path.read_text())
    assert saved["constants"]["b_bend"] == fit["fitted"]["b_bend"]
    assert saved["shapes"]["dish"]["width"] == fit["fitted"]["dish.width"]
    again = ringjump.simulate("dish", level=1, particles=32, dt=4e-5, constants=str(path))
    assert again["apex_height_m"] == fit["simulated_m"][0]
