"""The examples of python/examples run as a new user would run them, and say what they should."""
import os
import re
import subprocess
import sys

EXAMPLES = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "examples")


def run(script, *args):
    done = subprocess.run([sys.executable, os.path.join(EXAMPLES, script), *args],
                          capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_traced_shape():
    out = run("traced_shape.py")
    rest, apex = (float(x) for x in re.search(r"([\d.]+) mm at rest, apex ([\d.]+) mm", out).groups())
    assert "200 points (clockwise, turned round) -> 64 particles" in out and apex > rest + 1  # it jumps
    distance_mm = float(re.search(r"at most ([\d.]+) mm from the outline", out).group(1))
    assert 0 < distance_mm < 1


def test_fit_my_heights():
    out = run("fit_my_heights.py")
    b_bend = float(re.search(r"b_bend = ([\d.e+-]+) \+-", out).group(1))
    assert 1e-6 < b_bend < 1e-3 and out.count("measured") == 4


def test_sobol_study():
    out = run("sobol_study.py", "16")
    assert "64 runs" in out  # N (k + 2) with N = 16, k = 2
    indices = re.findall(r"S1 = ([+-][\d.]+)  ST = ([\d.]+)", out)
    assert len(indices) == 2
    # The bending damper governs the dish's height far more than the kinetic friction does.
    assert float(indices[0][1]) > float(indices[1][1])


def test_table1_row(tmp_path):
    out = run("table1_row.py", str(tmp_path / "dish.png"))
    assert out.count("dish") >= 4 and os.path.getsize(tmp_path / "dish.png") > 0


def test_the_sobol_figure_draws_the_second_order_indices(tmp_path):
    """The figure script ringjump sensitivity runs, on a saved Sobol analysis with S2."""
    root = os.path.dirname(os.path.dirname(EXAMPLES))
    analysis = os.path.join(root, "results", "sensitivity", "study-dish-sobol.json")
    png = tmp_path / "sobol.png"
    done = subprocess.run([sys.executable, os.path.join(root, "tools", "plots", "plot_sensitivity.py"),
                           analysis, str(png)], capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert png.stat().st_size > 20000
