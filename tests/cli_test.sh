#!/usr/bin/env bash
# Command-line behaviour of `ringjump`: exit codes and messages for good and bad input.
# Usage: cli_test.sh PATH/TO/ringjump
set -u
ringjump=$1
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
passed=0 failed=0

# expect CODE PATTERN ARGS...: run ringjump ARGS, check the exit code and that stdout+stderr
# contain PATTERN (an extended regex).
expect() {
    local code=$1 pattern=$2
    shift 2
    local out
    out=$("$ringjump" "$@" 2>&1)
    local got=$?
    if [[ $got -eq $code ]] && grep -Eq -- "$pattern" <<<"$out"; then
        passed=$((passed + 1))
    else
        failed=$((failed + 1))
        echo "FAIL: ringjump $* -> exit $got (wanted $code), output:"
        echo "$out" | head -5
    fi
}

# A traced shape: the circle, 64 particles, counterclockwise, on the ground.
python3 - "$work" <<'PY'
import math, sys
work = sys.argv[1]
n, r = 64, 0.05
pts = [(r * math.sin(2 * math.pi * j / n), r - r * math.cos(2 * math.pi * j / n)) for j in range(n)]
def write(name, points, header="x,y"):
    with open(f"{work}/{name}", "w") as f:
        f.write(header + "\n")
        f.writelines(f"{x!r},{y!r}\n" for x, y in points)
write("circle.csv", pts)
write("clockwise.csv", pts[::-1])
write("header.csv", pts, header="x;y")
write("short.csv", pts[:5])
stretched = [(1.1 * x, y) for x, y in pts]
write("stretched.csv", stretched)
with open(f"{work}/garbage.csv", "w") as f:
    f.write("x,y\n0,0\n0.001,abc\n")
PY

# The README's table of constants is the program's (ringjump constants --markdown).
readme=$(dirname "$0")/../README.md
"$ringjump" constants --markdown >"$work/constants.md"
if python3 - "$readme" "$work/constants.md" <<'PY'
import sys
readme, table = (open(p).read() for p in sys.argv[1:3])
start = readme.index("<!-- ringjump constants --markdown -->\n") + len("<!-- ringjump constants --markdown -->\n")
sys.exit(readme[start:readme.index("<!-- end of ringjump constants -->")] != table)
PY
then passed=$((passed + 1)); else failed=$((failed + 1)); echo "FAIL: README's constants table differs from 'ringjump constants --markdown'"; fi
expect 0 'k_ground +--k-ground +N/m' constants
# A flag per row of the table, with the table's validation.
expect 2 "mu_static = -1 must be non-negative" simulate --shape oval --level 1 --mu-static -1 --mu-kinetic 0
expect 2 "k_ground = 0 must be positive" simulate --shape oval --level 1 --k-ground 0
# A ring damped far past critical is refused at once at the default step, not run for a minute.
expect 2 "too heavy for the default step: its ovalling mode is damped" simulate --shape dish --b-bend 1e-2

expect 0 '"apex_height_m"' simulate --shape oval --energy 0.0793 --json
for key in takeoff_time_s conversion conversion_paper stored_energy_J steps wall_time_s energy_residual; do
    expect 0 "\"$key\"" simulate --shape oval --level 1 --json
done
expect 0 'apex height' simulate --shape oval --level 1
expect 0 'never left the ground' simulate --shape "$work/circle.csv"
expect 0 '"took_off": false' simulate --shape "$work/circle.csv" --json
expect 0 '"status": "ok"' simulate --shape oval --level 1 --record "$work/rec" --json --record-every 100
for f in series.csv frames.csv outcome.json initial_shape.csv; do
    if [[ -s "$work/rec/$f" ]]; then passed=$((passed + 1)); else failed=$((failed + 1)); echo "FAIL: --record wrote no $f"; fi
done
expect 2 "unknown shape 'blob'" simulate --shape blob
expect 2 "does not exist" simulate --shape "$work/missing.csv"
expect 2 ":1: expected the header 'x,y'" simulate --shape "$work/header.csv"
expect 2 ":3: '0.001,abc' is not a pair" simulate --shape "$work/garbage.csv"
expect 2 "a ring needs at least 8" simulate --shape "$work/short.csv"
expect 2 "clockwise" simulate --shape "$work/clockwise.csv"
expect 2 "edge 0 .* must be l" simulate --shape "$work/stretched.csv"
expect 2 "has 64" simulate --shape "$work/circle.csv" --particles 32
expect 2 "fixes its own stored energy" simulate --shape "$work/circle.csv" --energy 0.05
# A traced circle stores next to nothing (under the 1e-5 J floor): no conversion is reported.
expect 0 '"conversion": null' simulate --shape "$work/circle.csv" --json
expect 0 'conversion +none: .* under the floor' simulate --shape "$work/circle.csv"
# Seeds are whole numbers from 0 to 2^63 - 1: never clamped or wrapped round.
expect 2 "--seed: a seed is a whole number from 0 to 9223372036854775807, not 9223372036854775808" predict --shape dish --level 1 --seed 9223372036854775808
expect 2 "--seed: a seed is a whole number from 0 to 9223372036854775807, not '-1'" fit-threads --shape dish --level 1 --seed -1
expect 2 "--seed: a seed is a whole number" optimize --seed 1.5
expect 2 "--seed: a seed is a whole number" reproduce --seed -3
# Arc positions are in [0, 1): 1 is the same point as 0.
expect 2 "payloads\[0\]\.at = 1 must be an arc position .*same point as 0" simulate --shape oval --level 1 --payload 1:0.002
expect 2 "segments\[0\]\.to = 1 must be an arc position" simulate --shape oval --level 1 --segment 0.9:1:5:3
expect 2 "non-physical constant: k_ground" simulate --shape oval --k-ground -5
expect 2 "non-physical constant: mu_kinetic" simulate --shape oval --mu-kinetic 0.9
expect 2 "cannot be built: .*(closer to itself|elastic limit)" simulate --shape oval --energy 0.3
expect 2 "must be finite and non-negative" simulate --shape oval --energy -1
expect 2 "levels are 1, 2, 3" simulate --shape oval --level 4
expect 2 "dt = .* must be positive" simulate --shape oval --dt 0
expect 2 "nonsense" simulate --nonsense
expect 3 "largest stable step .* try --dt" simulate --shape oval --dt 2e-4 --b-bend 0  # undamped: the bending spring alone
# The main job, short. It prints the dish preset at the same energy, which the preset's fit puts
# within 0.3 % of the paper's simulated 1171 mm (the default step's error, and the integrator's
# change since the fit); and it says whether the best is above or below the dish, as it is.
if out=$("$ringjump" optimize --evals 40 --starts 1 --quiet 2>&1) && python3 - "$out" <<'PY'
import re, sys
text = sys.argv[1]
dish = float(re.search(r"^\s+dish\s+([\d.]+)", text, re.M).group(1))
best = float(re.search(r"^\s+best\s+([\d.]+)", text, re.M).group(1))
assert abs(dish - 1171) < 0.003 * 1171, dish
word = "above" if best >= dish else "below"
assert f"% {word} the dish" in text, (best, dish, text)
PY
then passed=$((passed + 1)); else failed=$((failed + 1)); echo "FAIL: the main job's dish or its comparison"; fi
for shape in cap cup peanut dish; do
    expect 0 '"apex_height_m"' simulate --shape $shape --level 1 --json
done
expect 2 "no preset|unknown shape 'bowl'" simulate --shape bowl --level 3
echo '{"shape": {"basis": "bumps", "bumps": [{"at": 0, "width": 0.01, "height": -1}]}}' > "$work/sharp.json"
expect 2 "cannot be built: it bends past the elastic limit" simulate --shape "$work/sharp.json" --level 3
echo '{"shape": {"basis": "bumps", "bumps": [{"at": 0, "width": 0.08, "height": -1}]}}' > "$work/gentle.json"
expect 0 '"apex_height_m"' simulate --shape "$work/gentle.json" --energy 0.05 --json
echo '{"shape": ' > "$work/broken.json"
expect 2 "broken.json: not valid JSON" simulate --shape "$work/broken.json"

# reproduce: the same numbers on 1 and 2 threads, and the paper's findings.
"$ringjump" reproduce --json --results "" --threads 1 > "$work/r1.json"
"$ringjump" reproduce --json --results "" --threads 2 > "$work/r2.json"
if python3 - "$work/r1.json" "$work/r2.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
key = lambda d: [(r["shape"], r["level"], r["apex_height_m"], r["takeoff_time_s"], r["conversion"]) for r in d["rows"]]
assert key(a) == key(b), "thread counts differ"
assert len(a["rows"]) == 12
for r in a["rows"]:
    for k in ("shape", "level", "apex_height_m", "takeoff_time_s", "conversion", "conversion_paper",
              "paper_simulation_m", "experiment_m"):
        assert k in r, k
c = a["checks"]
assert c["order_level3"] and c["order_level2"] and c["order_level1"], c
assert c["dish_over_cap_level3"] >= 2, c
# The presets fitted to the paper's simulation (dish, peanut at level 3) stay within 0.3 % of it.
assert c["fitted_level3_relative_error"] < 3e-3, c
assert c["takeoff_within_factor_1_5_level3"] == 4, c
PY
then passed=$((passed + 1)); else failed=$((failed + 1)); echo "FAIL: reproduce"; fi

# bench: the study writes its table, data and figure; the stress suite its report.
expect 0 "What the defaults give" bench --quick --scenes dish:1 --results "$work/bench"
if [[ -s "$work/bench/work-precision.csv" && -s "$work/bench/work-precision.md" ]] &&
   head -c 8 "$work/bench/work-precision.png" | grep -q PNG; then
    passed=$((passed + 1))
else
    failed=$((failed + 1)); echo "FAIL: bench --quick did not write csv, md and png"
fi
expect 2 "is not SHAPE:LEVEL" bench --quick --scenes bowl:3 --results "$work/bench"
expect 0 "Stability under stress" bench --stress --quick --results "$work/stress"
expect 0 "integrator\": \"explicit\"" simulate --shape cap --level 1 --integrator explicit --json
expect 2 "integrator" simulate --shape cap --integrator rk4
expect 3 "largest stable step" simulate --shape cap --integrator explicit --dt 1e-6

# optimize: a short search writes a shape file that `simulate` runs again to the same height;
# bad problems and options are refused; an interrupted search resumes to the same answer.
small="$work/small-optimize.json"
python3 - "$small" <<'PY'
import json, sys
json.dump({"objective": "height", "level": 1, "particles": 32,
           "shape": {"basis": "fourier", "cosines": [-1, 0, 0], "sines": [0, 0, 0]},
           "variables": [{"names": ["cosines[1]", "cosines[2]"], "lower": -1, "upper": 1}],
           "search": {"global": "cmaes", "local": "bobyqa", "evaluations": 40, "starts": 2, "seed": 3},
           "simulation": {"dt_s": 2e-5}}, open(sys.argv[1], "w"))
PY
expect 0 "above the dish" optimize --problem "$small" --quiet --out "$work/opt/best.json"
# Confined to a hair's breadth about the cap (which jumps lower than the dish), the best is
# below the dish, and says so.
python3 - "$small" "$work/near-cap.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
d["shape"] = {"basis": "bumps", "bumps": [{"at": 0, "width": 0.046, "height": -1}]}
d["variables"] = [{"name": "bumps[0].width", "lower": 0.0459, "upper": 0.0461}]
d["search"]["evaluations"] = 12
json.dump(d, open(sys.argv[2], "w"))
PY
expect 0 "below the dish" optimize --problem "$work/near-cap.json" --quiet
if "$ringjump" optimize --problem "$small" --quiet --json > "$work/opt.json" &&
   "$ringjump" simulate --shape "$work/opt/best.json" --dt 2e-5 --json > "$work/resim.json" &&
   python3 - "$work/opt.json" "$work/resim.json" "$work/opt/best.json" <<'PY'
import json, sys
opt, resim, saved = (json.load(open(p)) for p in sys.argv[1:4])
for key in ("best_parameters", "coordinates_m", "outcome", "dish", "evaluations", "wall_time_s"):
    assert key in opt, key
assert len(opt["coordinates_m"]) == 32
assert opt["outcome"]["apex_height_m"] == resim["apex_height_m"], (opt["outcome"], resim)
assert saved["optimum"]["outcome"]["apex_height_m"] == resim["apex_height_m"]
assert opt["evaluations"] <= 80
PY
then passed=$((passed + 1)); else failed=$((failed + 1)); echo "FAIL: optimize --json / --out / simulate"; fi
expect 130 "run the same command again" optimize --problem "$small" --quiet --checkpoint "$work/ck.json" --interrupt-after 30
if "$ringjump" optimize --problem "$small" --quiet --checkpoint "$work/ck.json" --json > "$work/resumed.json" &&
   python3 - "$work/opt.json" "$work/resumed.json" <<'PY'
import json, sys
a, b = (json.load(open(p)) for p in sys.argv[1:3])
assert a["best_parameters"] == b["best_parameters"] and a["best_score"] == b["best_score"]
assert b["new_evaluations"] < b["evaluations"]
PY
then passed=$((passed + 1)); else failed=$((failed + 1)); echo "FAIL: optimize resume"; fi
expect 2 "checkpoint .* belongs to another" optimize --problem "$small" --quiet --checkpoint "$work/ck.json" --seed 4
# Every input that changes a score is in the fingerprint: another ring is refused, naming it.
expect 2 "checkpoint .* belongs to another.*constants.payloads" optimize --problem "$small" --quiet --checkpoint "$work/ck.json" --payload 0.5:0.002
expect 2 "checkpoint .* belongs to another.*constants.segments" optimize --problem "$small" --quiet --checkpoint "$work/ck.json" --segment 0.2:0.3:5:3
expect 2 "unknown global algorithm 'magic'" optimize --problem "$small" --algorithm magic
expect 2 "no such file or embedded problem" optimize --problem "$work/missing.json"
echo '{"objective": "height", "level": 1, "shape": {"basis": "fourier", "cosines": [-1], "sines": [0]}, "variables": [{"name": "cosines[3]", "lower": -1, "upper": 1}]}' > "$work/badvar.json"
expect 2 "badvar.json: variables: .*cosines\[3\]" optimize --problem "$work/badvar.json"
echo '{"objective": "height", "level": 1,' > "$work/broken.json"
expect 2 "broken.json: not valid JSON" optimize --problem "$work/broken.json"

# calibrate: bad data files are refused with the file, line and what is wrong.
printf 'shape,level\ndish,3\n' > "$work/nocol.csv"
expect 2 "nocol.csv:1: the header has no column 'height_mm'" calibrate --data "$work/nocol.csv"
# --save is checked as parsed, before the fit: an empty path, a folder.
expect 2 "--save: an empty path" calibrate --save ''
expect 4 "--save '$work/new/': names a folder" calibrate --save "$work/new/"
echo '{"measurements": [{"shape": "dish", "level": 3, "height_mm": 100, "height_m": 0.1}]}' > "$work/two-units.json"
expect 2 "two-units.json: measurements\[0\]: both height_mm and height_m" calibrate --data "$work/two-units.json"
printf 'shape,level,height_mm\nbowl,3,500\n' > "$work/badshape.csv"
expect 2 "badshape.csv:2: unknown shape 'bowl'" calibrate --data "$work/badshape.csv"
printf 'shape,level,height_mm\ndish,3,-500\n' > "$work/neg.csv"
expect 2 "neg.csv:2: the measured height must be positive" calibrate --data "$work/neg.csv"
expect 2 "unknown parameter 'stiffness'" calibrate --params stiffness --no-cv
printf 'shape,level,height_mm\ndish,3,1180\n' > "$work/dish.csv"
expect 2 "the data name no shape 'cap'" calibrate --data "$work/dish.csv" --params cap.width --no-cv

# render: a short scene draws every figure, of the expected kind, not empty.
if "$ringjump" render --shape oval --energy 0.02 --particles 32 --out "$work/render" --quiet; then
    ok=1
    for f in strip.png force.png energies.png shape.png; do
        [[ -s "$work/render/$f" ]] && head -c 8 "$work/render/$f" | grep -q PNG || { ok=0; echo "FAIL: render $f"; }
    done
    [[ -s "$work/render/jump.gif" ]] && head -c 6 "$work/render/jump.gif" | grep -q GIF8 || { ok=0; echo "FAIL: render jump.gif"; }
    if ((ok)); then passed=$((passed + 1)); else failed=$((failed + 1)); fi
else
    failed=$((failed + 1)); echo "FAIL: render exited non-zero"
fi
expect 2 "unknown shape 'bowl'" render --shape bowl --out "$work/render-bad"

# sensitivity: a small Morris study, whole and in two shards merged, gives the same analysis.
cat > "$work/study-small.json" <<'JSON'
{"description": "test", "shape": "cup", "level": 1, "particles": 32, "dt_s": 2e-5,
 "method": "morris", "trajectories": 3, "levels": 4, "seed": 2,
 "parameters": [{"name": "b_bend", "lower": 1e-5, "upper": 4e-5, "log": true},
                {"name": "bumps[0].width", "lower": 0.05, "upper": 0.06}]}
JSON
expect 0 "mu\* \[mm\] +mu\*_conf \[mm\]" sensitivity --study "$work/study-small.json" --results "$work/sens" --quiet
# The analysis carries SALib's names (morris.analyze's mu, mu_star, sigma, mu_star_conf; names).
if python3 - "$work/sens/study-small.json" <<'PY'
import json, sys
a = json.load(open(sys.argv[1]))
assert a["names"] == ["b_bend", "bumps[0].width"], a["names"]
assert all(len(a[key]) == 2 for key in ("mu", "mu_star", "sigma", "mu_star_conf"))
assert not any(key in a for key in ("mu_m", "mu_star_m", "sigma_m"))
PY
then passed=$((passed + 1)); else failed=$((failed + 1)); echo "FAIL: sensitivity JSON lacks SALib's Morris names"; fi
if "$ringjump" sensitivity --study "$work/study-small.json" --results "$work/shards" --shard 1/2 --quiet >/dev/null &&
   "$ringjump" sensitivity --study "$work/study-small.json" --results "$work/shards" --shard 2/2 --quiet >/dev/null &&
   "$ringjump" merge "$work"/shards/study-small.shard-*-of-2.csv --results "$work/merged" >/dev/null &&
   cmp -s "$work/sens/study-small.json" "$work/merged/study-small.json" &&
   cmp -s "$work/sens/study-small.csv" "$work/merged/study-small.csv" &&
   head -c 8 "$work/merged/study-small.png" | grep -q PNG; then
    passed=$((passed + 1))
else
    failed=$((failed + 1)); echo "FAIL: sensitivity shards merged differ from the whole study"
fi
expect 2 "a part is missing" merge "$work/shards/study-small.shard-1-of-2.csv" --results "$work/merged2"
# A design exported in SALib's layout and run back as a study's "design" (relative to the study
# file, from another folder) gives the same runs and the same indices.
python3 - "$work/study-small.json" "$work" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
del d["parameters"][0]["log"]
json.dump(d, open(f"{sys.argv[2]}/study-lin.json", "w"))
del d["trajectories"]
d["design"] = "lin-design.txt"
json.dump(d, open(f"{sys.argv[2]}/study-imp.json", "w"))
PY
expect 0 "wrote the 9 rows of the design of study-lin" sensitivity --study "$work/study-lin.json" --export-design "$work/lin-design.txt"
if [[ ! -e "$work/study-lin.csv" ]] && head -1 "$work/lin-design.txt" | grep -qx "# b_bend bumps\[0\].width" &&
   "$ringjump" sensitivity --study "$work/study-lin.json" --results "$work/lin" --quiet >/dev/null &&
   (cd / && "$ringjump" sensitivity --study "$work/study-imp.json" --results "$work/imp" --quiet >/dev/null) &&
   python3 - "$work/lin/study-lin.json" "$work/imp/study-imp.json" <<'PY'
import json, math, sys
a, b = (json.load(open(f)) for f in sys.argv[1:])
assert a["runs"] == b["runs"] == 9
for key in ("mu", "mu_star", "sigma"):
    assert all(math.isclose(x, y, rel_tol=1e-9, abs_tol=1e-12) for x, y in zip(a[key], b[key])), key
PY
then passed=$((passed + 1)); else failed=$((failed + 1)); echo "FAIL: an exported design run back differs"; fi
printf '# bumps[0].width b_bend\n0.055 2e-5\n0.06 2e-5\n' > "$work/swapped-design.txt"
python3 - "$work/study-imp.json" "$work/study-swapped.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); d["design"] = "swapped-design.txt"; json.dump(d, open(sys.argv[2], "w"))
PY
expect 2 "swapped-design.txt:1: the names line .* is not the study's parameters" sensitivity --study "$work/study-swapped.json" --results "$work/x" --quiet
printf '# b_bend bumps[0].width\n2e-5 0.055\n2e-5 0.07\n' > "$work/lin-design.txt"
expect 2 "study-imp.json: design: .*lin-design.txt:3: value 2: 0.07 is outside its bounds" sensitivity --study "$work/study-imp.json" --results "$work/x" --quiet
expect 2 "expected I/N" sensitivity --study "$work/study-small.json" --shard 3 --results "$work/x"
expect 2 "no such file or embedded study" sensitivity --study nothing-here


# Issue 15: every bad input exits 2 naming the place, an output that cannot be written exits 4
# before the work, nothing is overwritten or lost.
echo '{"shape": {"basis": "bumps", "bumps": [{"at": 0.5, "width": 0.08, "height": -1}]}, "validty": {}}' > "$work/misspelt.json"
expect 2 "misspelt.json: validty: unknown key" simulate --shape "$work/misspelt.json"
echo '{"shape": {"basis": "bumps", "bumps": [{"at": 0.5, "width": 0.08, "height": -1}]}, "validity": "strict"}' > "$work/wrongtype.json"
expect 2 "wrongtype.json: validity: expected an object" simulate --shape "$work/wrongtype.json"
echo '{"particles": 64, "particles": 32, "shape": {"basis": "fourier", "cosines": [-1], "sines": [0]}}' > "$work/twice.json"
expect 2 "twice.json: particles: duplicate key" simulate --shape "$work/twice.json"
echo '{"shape": {"basis": "bumps", "bumps": [{"at": 1e400, "width": 0.08, "height": -1}]}}' > "$work/huge.json"
expect 2 "huge.json: not valid JSON: number overflow" simulate --shape "$work/huge.json"
echo '{"shape": {"basis": "fourier", "cosines": [-1], "sines": [0]}} trailing' > "$work/trailing.json"
expect 2 "trailing.json: not valid JSON" simulate --shape "$work/trailing.json"
echo '{"particles": 1e9, "shape": {"basis": "fourier", "cosines": [-1], "sines": [0]}}' > "$work/many.json"
expect 2 "many.json: particles: .*limit|many.json: particles: .*4096" simulate --shape "$work/many.json"
echo '{"shape": {"basis": "bumps", "bumps": [{"at": 1.5, "width": 0.08, "height": -1}]}}' > "$work/at.json"
expect 2 "at.json: shape.bumps\[0\].at: 1.5 is out of range" simulate --shape "$work/at.json"
expect 2 "is a folder" simulate --shape "$work"
expect 2 "--particles 100000: must be from 8 to 4096" simulate --shape oval --particles 100000
expect 2 "--particles 5000: must be from 8 to 4096" render --shape oval --particles 5000 --out "$work/render-big"
expect 2 "above the limit of 5e\+07 steps" simulate --shape oval --dt 1e-12
expect 2 "1e-29 J is below the least" simulate --shape oval --energy 1e-29
expect 2 "command line: .*--particles" simulate --shape oval --particles abc
expect 4 "--record '/proc/ringjump-no/rec': cannot make" simulate --shape oval --record /proc/ringjump-no/rec
python3 - "$work/circle.csv" "$work/bom.csv" <<'PY'
import sys
rows = open(sys.argv[1]).read().splitlines()
with open(sys.argv[2], "w", newline="") as f:
    f.write("\ufeff" + rows[0] + "\r\n" + "".join(f'"{r.split(",")[0]}",{r.split(",")[1]}\r\n' for r in rows[1:]))
PY
expect 0 '"took_off": false' simulate --shape "$work/bom.csv" --json
# optimize: outputs checked before the search, a misspelt or wrong-typed problem refused.
expect 4 "--trace '$work/circle.csv/t.csv'" optimize --problem "$small" --quiet --trace "$work/circle.csv/t.csv"
expect 4 "--out '$work': is a folder" optimize --problem "$small" --quiet --out "$work"
python3 - "$small" "$work/searchlist.json" "$work/starts.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1])); d["search"] = []; json.dump(d, open(sys.argv[2], "w"))
d = json.load(open(sys.argv[1])); d["search"]["starts"] = 1e10; json.dump(d, open(sys.argv[3], "w"))
PY
expect 2 "searchlist.json: search: expected an object" optimize --problem "$work/searchlist.json" --quiet
expect 2 "starts.json: search.starts: .*out of range" optimize --problem "$work/starts.json" --quiet
expect 2 "--starts 0: must be from 1" optimize --problem "$small" --quiet --starts 0
expect 0 "(above|below) the dish" optimize --problem "$small" --quiet --threads 100000 --evals 12 --starts 1
# A checkpoint that does not replay (one record moved, the checksum made to match) is refused
# with exit 2 and left byte for byte as it was.
expect 130 "run the same command again" optimize --problem "$small" --quiet --checkpoint "$work/ck2.json" --interrupt-after 30
cp "$work/ck2.json" "$work/ck2.orig"
python3 - "$work/ck2.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
d["starts"][0]["records"][3]["x"][0] += 0.01
open(sys.argv[1], "w").write(json.dumps(d) + "\n")
PY
cp "$work/ck2.json" "$work/ck2.edited"
expect 2 "ck2.json.*checksum" optimize --problem "$small" --quiet --checkpoint "$work/ck2.json"
if cmp -s "$work/ck2.json" "$work/ck2.edited"; then passed=$((passed + 1)); else failed=$((failed + 1)); echo "FAIL: a refused checkpoint was changed"; fi
cp "$work/ck2.orig" "$work/ck2.json"
# SIGTERM (a scheduler's time limit) stops like Ctrl-C: the checkpoint saved, exit 143, and the
# run resumes from it.
rm -f "$work/ck3.json"
# ESCH stops only at its budget (CMA-ES on two variables may converge before the signal).
"$ringjump" optimize --problem "$small" --quiet --checkpoint "$work/ck3.json" --evals 100000 --starts 1 \
    --algorithm esch --local none >/dev/null 2>&1 &
pid=$!
for _ in $(seq 200); do [[ -s "$work/ck3.json" ]] && break; sleep 0.1; done
sleep 1; kill -TERM $pid; wait $pid; code=$?
if [[ $code -eq 143 && -s "$work/ck3.json" ]] && python3 -c "import json,sys; d=json.load(open(sys.argv[1])); assert d['starts'][0]['records']" "$work/ck3.json"; then
    passed=$((passed + 1))
else
    failed=$((failed + 1)); echo "FAIL: SIGTERM: exit $code, checkpoint $(ls -l "$work/ck3.json" 2>&1)"
fi
# calibrate: an absurd sigma, a folder for --results that cannot be made.
printf 'shape,level,height_mm,sigma_mm\ndish,3,1180,1e-300\n' > "$work/sigma.csv"
expect 2 "sigma.csv:2: sigma" calibrate --data "$work/sigma.csv" --no-cv
expect 4 "--results '$work/circle.csv/out'" calibrate --data "$work/dish.csv" --params b_bend --no-cv --results "$work/circle.csv/out"
expect 2 "--threads -1" calibrate --threads -1
expect 2 "--dt: must be in .0, 1e-3. s" calibrate --dt 0 --no-cv
expect 2 "--dt: must be in .0, 1e-3. s" predict --shape dish --constants "$work/fit.json" --dt 2e-3
# calibrate: a prior written wrongly or on a parameter not fitted; the default fit on the paper's
# data converges (issue 19: it ran to its iteration limit with the ground damper on a bound), with
# no parameter on a bound, chi2 per degree of freedom as defined and the covariance as a matrix.
expect 2 "--prior 'b_ground': expected NAME=WIDTH" calibrate --prior b_ground --no-cv
expect 2 "--prior 'b_ground=-1': expected NAME=WIDTH.*positive" calibrate --params b_ground --prior b_ground=-1 --no-cv
expect 2 "--prior b_ground: b_ground is not a fitted parameter" calibrate --data "$work/dish.csv" --params b_bend --prior b_ground=1 --no-cv
if "$ringjump" calibrate --no-cv --json --quiet > "$work/calibration.json" && python3 - "$work/calibration.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
assert d["solver"]["termination_type"] == "CONVERGENCE", d["solver"]["termination_type"]
assert all(v is None for v in d["at_bound"].values()), d["at_bound"]
assert "b_ground" not in d["parameters"], d["parameters"]
assert d["dof"] == len(d["rows"]) - len(d["parameters"]), d["dof"]
assert abs(d["chi2_per_dof"] - d["chi2"] / d["dof"]) < 1e-12 * d["chi2"]
n = len(d["parameters"])
assert len(d["covariance_log"]) == n and all(len(row) == n for row in d["covariance_log"])
assert d["identifiability"]["determined"] == n, d["identifiability"]
PY
then
    passed=$((passed + 1))
else
    failed=$((failed + 1)); echo "FAIL: the default calibration on the paper's data"
fi
# With a prior (a factor e either way) the ground damper can be fitted too, and converges.
expect 0 '"termination_type": "CONVERGENCE"' calibrate --no-cv --json --quiet --prior b_ground=1 \
    --params b_bend,b_ground,cap.width,cup.width,peanut.width,dish.width
# sensitivity: a scene that cannot run is refused before any run; a bad shard spec; merge
# checks every row.
python3 - "$work/study-small.json" "$work" <<'PY'
import json, sys
base = json.load(open(sys.argv[1]))
for name, change in {"dt0": {"dt_s": 0}, "p3": {"particles": 3}, "lvl9": {"level": 9},
                     "levels1": {"levels": 1}, "energy": {"level": None, "stored_energy_J": 5}}.items():
    d = dict(base); d.update(change); d = {k: v for k, v in d.items() if v is not None}
    json.dump(d, open(f"{sys.argv[2]}/study-{name}.json", "w"))
PY
expect 2 "study-dt0.json: dt_s: .*out of range" sensitivity --study "$work/study-dt0.json" --results "$work/x" --quiet
expect 2 "study-p3.json: particles: .*out of range" sensitivity --study "$work/study-p3.json" --results "$work/x" --quiet
expect 2 "study-lvl9.json: level: .*out of range" sensitivity --study "$work/study-lvl9.json" --results "$work/x" --quiet
expect 2 "study-levels1.json: levels: .*out of range" sensitivity --study "$work/study-levels1.json" --results "$work/x" --quiet
expect 2 "study-energy: scene" sensitivity --study "$work/study-energy.json" --results "$work/x" --quiet
expect 2 "--shard '1/3abc': expected I/N" sensitivity --study "$work/study-small.json" --shard 1/3abc --results "$work/x"
# A study whose every run fails (every dent too sharp to build) does not exit 0 with made-up
# statistics; a thread count far beyond the machine is capped, not a crash.
cat > "$work/study-allfail.json" <<'JSON'
{"shape": "cup", "level": 3, "particles": 64, "dt_s": 2e-5, "method": "sweep", "points": 2,
 "parameters": [{"name": "bumps[0].width", "lower": 0.01, "upper": 0.015}]}
JSON
expect 2 "study-allfail: all 2 runs failed; the first: row 0: invalid shape" sensitivity --study "$work/study-allfail.json" --results "$work/x" --quiet
expect 0 "mu\* \[mm\]" sensitivity --study "$work/study-small.json" --results "$work/sens-threads" --quiet --threads 100000
expect 2 "unknown parameter 'stiffness'" calibrate --params stiffness --no-cv --threads 100000
shard2="$work/shards/study-small.shard-2-of-2.csv"
cp "$shard2" "$work/shard2.orig"
head -c -7 "$work/shard2.orig" > "$shard2"
expect 2 "shard-2-of-2.csv: the last line is cut off" merge "$work"/shards/study-small.shard-*-of-2.csv --results "$work/m"
sed '6s/^1,/0,/' "$work/shard2.orig" > "$shard2"
expect 2 "shard-2-of-2.csv:6: row 0 does not belong to part 2" merge "$work"/shards/study-small.shard-*-of-2.csv --results "$work/m"
sed '5s/apex_height_m/apex_m/' "$work/shard2.orig" > "$shard2"
expect 2 "shard-2-of-2.csv:5: column .* is 'apex_m'" merge "$work"/shards/study-small.shard-*-of-2.csv --results "$work/m"
python3 - "$work/shard2.orig" "$shard2" <<'PY'
import sys
lines = open(sys.argv[1]).read().split("\n")
f = lines[5].split(","); f[1] = "0.5"; lines[5] = ",".join(f)
open(sys.argv[2], "w").write("\n".join(lines))
PY
expect 2 "shard-2-of-2.csv:6: column b_bend: 0.5 is not the design's value" merge "$work"/shards/study-small.shard-*-of-2.csv --results "$work/m"
python3 - "$work/shard2.orig" "$shard2" <<'PY'
import sys
lines = open(sys.argv[1]).read().split("\n")
f = lines[5].split(","); f[4] = "nan"; lines[5] = ",".join(f)
open(sys.argv[2], "w").write("\n".join(lines))
PY
expect 2 "shard-2-of-2.csv:6: column apex_height_m: 'nan' is not a finite number" merge "$work"/shards/study-small.shard-*-of-2.csv --results "$work/m"
cp "$work/shard2.orig" "$shard2"
expect 0 "mu\* \[mm\]" merge "$work"/shards/study-small.shard-*-of-2.csv --results "$work/m"
# Thread-held shapes: the outcome carries the hold; a layout that needs a thread to push is
# bad input; a thread layout's keys are read strictly.
echo '{"shape": {"basis": "threads", "threads": [{"at": 0.0, "length_ratio": 1}, {"at": 0.42, "length_ratio": 0.8}, {"at": 0.58, "length_ratio": 0.8}]}}' > "$work/threads.json"
expect 0 '"hold".*' simulate --shape "$work/threads.json" --level 2 --json
expect 0 '"tension_N"' simulate --shape "$work/threads.json" --level 2 --json
echo '{"shape": {"basis": "threads", "threads": [{"at": 0.25, "length_ratio": 1}, {"at": 0.75, "length_ratio": 1}, {"at": 0.5, "length_ratio": 40}]}}' > "$work/push.json"
expect 2 'would have to push' simulate --shape "$work/push.json" --level 2
echo '{"shape": {"basis": "threads", "threads": [{"at": 0.1, "length_ratio": 1}, {"at": 0.5, "lenght": 1}]}}' > "$work/typo.json"
expect 2 'shape.threads\[1\].lenght: unknown key' simulate --shape "$work/typo.json"
# fit-threads: a start it cannot use is refused before any fit, saying which and why.
expect 2 "start '0.1,0.5' has 2 threads, --count is 3" fit-threads --shape dish --level 1 --start 0.1,0.5
expect 2 "'x' is not u or u:ratio" fit-threads --shape dish --level 1 --start 0.1,x,0.5
expect 2 "at = 1.5 must be in \[0, 1\)" fit-threads --shape dish --level 1 --start 0.1,1.5,0.5
# fit-threads fits on the shape's own ring (issue 17), and its --out file is a shape file that
# simulate runs again to the height it reported (on that ring).
cat > "$work/payload-shape.json" <<'JSON'
{"shape": {"basis": "fourier", "cosines": [-1, 0.2], "sines": [0, 0]}, "particles": 32,
 "ring": {"diameter_m": 0.15, "mass_kg": 0.0069, "payloads": [{"at": 0.5, "mass_kg": 0.001}]}}
JSON
if "$ringjump" fit-threads --shape "$work/payload-shape.json" --level 1 --starts 1 --iterations 3 --threads 1 \
       --dt 4e-5 --json --out "$work/payload-threads.json" > "$work/payload-fit.json" &&
   python3 - "$ringjump" "$work" <<'PY'
import json, subprocess, sys
rj, work = sys.argv[1], sys.argv[2]
fit = json.load(open(f"{work}/payload-fit.json"))
shape = json.load(open(f"{work}/payload-threads.json"))
assert shape["ring"]["payloads"][0]["mass_kg"] == 0.001, shape.get("ring")
out = json.loads(subprocess.run([rj, "simulate", "--shape", f"{work}/payload-threads.json", "--dt", "4e-5", "--json"],
                                check=True, capture_output=True, text=True).stdout)
assert out["apex_height_m"] == fit["threads_apex_m"] and not out["uniform_ring"], (out["apex_height_m"], fit["threads_apex_m"])
PY
then passed=$((passed + 1)); else failed=$((failed + 1)); echo "FAIL: fit-threads on a shape's own ring, its --out run again"; fi

# Issue 20: ringjump alone prints its help (and does not start the main job); --version gives
# CMake's version and the commit; every command's help ends with examples.
expect 0 "^  ringjump optimize +the main job"
version=$(sed -n 's/^project(ringjump VERSION \([0-9.]*\).*/\1/p' "$(dirname "$0")/../CMakeLists.txt")
expect 0 "^ringjump $version, commit [0-9a-f]{7}|^ringjump $version, commit unknown" --version
for command in simulate reproduce fit-presets bench optimize calibrate render fit-threads sensitivity merge predict; do
    expect 0 "^  ringjump $command( |$)" $command --help
done

# Issue 19: a saved fit run back through simulate --constants gives the fit's own heights.
printf 'shape,level,height_mm\ndish,1,560\ncap,1,280\n' > "$work/two-rows.csv"
expect 0 "saved the fit to" calibrate --data "$work/two-rows.csv" --params b_bend,dish.width --particles 32 --dt 4e-5 \
    --no-cv --max-iterations 2 --quiet --save "$work/saved-fit.json"
if python3 - "$ringjump" "$work/saved-fit.json" <<'PY'
import json, subprocess, sys
rj, path = sys.argv[1], sys.argv[2]
fit = json.load(open(path))
assert fit["posterior"]["parameters"], fit
for row in fit["fit"]["rows"]:
    out = json.loads(subprocess.run([rj, "simulate", "--shape", row["shape"], "--level", str(row["level"]),
                                     "--particles", "32", "--dt", "4e-5", "--constants", path, "--json"],
                                    check=True, capture_output=True, text=True).stdout)
    assert out["apex_height_m"] == row["fitted_m"], (row, out["apex_height_m"])
PY
then passed=$((passed + 1)); else failed=$((failed + 1)); echo "FAIL: the saved fit does not give the fit's heights"; fi
# Issue 17: a JSON data file carries its ring; the saved fit carries it on, and runs it back.
cat > "$work/servo-data.json" <<'JSON'
{"ring": {"preset": "paper", "segments": [{"from": 0.45, "to": 0.55, "rigidity_factor": 4}],
          "payloads": [{"at": 0.5, "mass_kg": 0.002}]},
 "measurements": [{"shape": "dish", "level": 1, "height_mm": 250}, {"shape": "cap", "level": 1, "height_mm": 250}]}
JSON
expect 0 "saved the fit to" calibrate --data "$work/servo-data.json" --params b_bend --particles 32 --dt 4e-5 \
    --no-cv --max-iterations 1 --quiet --save "$work/servo-fit.json"
if python3 - "$ringjump" "$work/servo-fit.json" <<'PY'
import json, subprocess, sys
rj, path = sys.argv[1], sys.argv[2]
fit = json.load(open(path))
assert fit["ring"]["payloads"][0]["mass_kg"] == 0.002, fit.get("ring")
for row in fit["fit"]["rows"]:
    out = json.loads(subprocess.run([rj, "simulate", "--shape", row["shape"], "--level", str(row["level"]),
                                     "--particles", "32", "--dt", "4e-5", "--constants", path, "--json"],
                                    check=True, capture_output=True, text=True).stdout)
    assert out["apex_height_m"] == row["fitted_m"] and not out["uniform_ring"], (row, out["apex_height_m"])
PY
then passed=$((passed + 1)); else failed=$((failed + 1)); echo "FAIL: a JSON data file's ring does not reach the fit and its saved file"; fi
echo '{"measurements": [{"shape": "dish", "level": 1, "height": 250}]}' > "$work/servo-bad.json"
expect 2 "servo-bad.json: measurements\[0\].height: unknown key" calibrate --data "$work/servo-bad.json" --no-cv
# The default set on data naming two of the presets: their widths and b_bend, not the others'.
expect 0 "dish.width" calibrate --data "$work/two-rows.csv" --particles 32 --dt 4e-5 --no-cv --max-iterations 1 --quiet
mkdir -p "$work/keep" && echo '{"constants": {}}' > "$work/keep/fit.json"
expect 4 "--save .*is a folder" calibrate --data "$work/two-rows.csv" --save "$work/keep"

# Issue 19: constants files (--constants) under explicit flags; predict over a posterior.
echo '{"constants": {"b_bend": 4e-5}, "shapes": {"dish": {"width": 0.06}},
  "posterior": {"parameters": ["b_bend", "dish.width"], "covariance_log": [[0.09, 0.01], [0.01, 0.004]]}}' > "$work/fit.json"
apex() { "$ringjump" simulate --shape dish --level 1 --particles 32 --dt 4e-5 --json "$@" | python3 -c "import json,sys; print(json.load(sys.stdin)['apex_height_m'])"; }
paper=$(apex) fitted=$(apex --constants "$work/fit.json") flagged=$(apex --constants "$work/fit.json" --b-bend 2e-5)
width_only=$(echo '{"constants": {}, "shapes": {"dish": {"width": 0.06}}}' > "$work/width.json"; apex --constants "$work/width.json")
if [[ "$paper" != "$fitted" && "$flagged" == "$width_only" ]]; then passed=$((passed + 1)); else
    failed=$((failed + 1)); echo "FAIL: --constants: paper $paper, file $fitted, file with --b-bend at the paper's $flagged, width alone $width_only"; fi
echo '{"constants": {"b_bnd": 4e-5}}' > "$work/typo-fit.json"
expect 2 "typo-fit.json: constants.b_bnd: unknown constant" simulate --shape dish --constants "$work/typo-fit.json"
expect 2 "typo-fit.json: constants.b_bnd" optimize --constants "$work/typo-fit.json"
expect 2 "no-such-fit.json" render --shape dish --constants "$work/no-such-fit.json" --out "$work/render-none"
expect 2 "required" predict --shape dish
expect 2 "samples 0: must be from 1" predict --shape dish --constants "$work/fit.json" --samples 0
expect 2 "quantile: must be from 0 to 1" predict --shape dish --constants "$work/fit.json" --quantile 2
one=$("$ringjump" predict --shape dish --level 1 --particles 32 --dt 4e-5 --constants "$work/fit.json" --samples 8 --seed 3 --threads 1 --json | grep -v made_by)
two=$("$ringjump" predict --shape dish --level 1 --particles 32 --dt 4e-5 --constants "$work/fit.json" --samples 8 --seed 3 --threads 2 --json | grep -v made_by)
if [[ -n "$one" && "$one" == "$two" ]] && grep -q '"q95_m"' <<<"$one"; then passed=$((passed + 1)); else
    failed=$((failed + 1)); echo "FAIL: predict on 1 and 2 threads differ or printed nothing"; fi
expect 0 "of 12 measured heights fall inside their 90 % band" reproduce --bands "$work/fit.json" --samples 2 --dt 4e-5 --results "$work/bands"
if grep -q "Predicted heights with the fit's uncertainty" "$work/bands/reproduction.md"; then passed=$((passed + 1)); else
    failed=$((failed + 1)); echo "FAIL: reproduce --bands wrote no bands"; fi
expect 2 "has no posterior" reproduce --bands "$work/width.json" --results ""
expect 0 "quantile 0.1 " predict --shape dish --level 1 --particles 32 --dt 4e-5 --constants "$work/fit.json" --samples 4 --quantile 0.1

# Issue 17: the ring description. The paper's ring by name is the default to the last digit; a
# shape file's "ring" is what the same flags give, and flags win over it; an optimum found on a
# ring carries it, so its file runs again on that ring; bad descriptions are clear errors.
ring_apex() { "$ringjump" simulate --level 1 --particles 32 --dt 4e-5 --json "$@" | python3 -c "import json,sys; print(json.load(sys.stdin)['apex_height_m'])"; }
python3 - "$work" <<'PY'
import json, sys
work = sys.argv[1]
shape = {"shape": {"basis": "fourier", "cosines": [-1, 0.2], "sines": [0, 0]}, "particles": 32}
json.dump(shape, open(f"{work}/plain-shape.json", "w"))
json.dump(dict(shape, ring={"diameter_m": 0.15, "mass_kg": 0.0069}), open(f"{work}/ring-shape.json", "w"))
json.dump({"diameter_m": 0.15, "mass_kg": 0.0069}, open(f"{work}/ring150.json", "w"))
small = json.load(open(f"{work}/small-optimize.json"))
small["ring"] = {"preset": "paper", "diameter_m": 0.12, "mass_kg": 0.0055}
small["search"]["evaluations"] = 20
json.dump(small, open(f"{work}/ring-optimize.json", "w"))
PY
default=$(ring_apex --shape "$work/plain-shape.json") named=$(ring_apex --shape "$work/plain-shape.json" --ring paper)
flags=$(ring_apex --shape "$work/plain-shape.json" --diameter 0.15 --mass 0.0069)
file=$(ring_apex --shape "$work/ring-shape.json") ring_file=$(ring_apex --shape "$work/plain-shape.json" --ring "$work/ring150.json")
over=$(ring_apex --shape "$work/ring-shape.json" --diameter 0.1 --mass 0.0046)
if [[ -n "$default" && "$default" == "$named" && "$flags" == "$file" && "$flags" == "$ring_file" &&
      "$flags" != "$default" && "$over" == "$default" ]]; then passed=$((passed + 1)); else
    failed=$((failed + 1)); echo "FAIL: ring: default $default, --ring paper $named, flags $flags, file $file, --ring file $ring_file, flags over the file $over"; fi
expect 0 "apex height" simulate --shape dish --level 3 --ring ring-stainless-150mm --particles 32 --dt 4e-5
expect 0 "apex height" simulate --shape dish --youngs-modulus 2e11 --width 0.012 --thickness 1.5e-4 --particles 32 --dt 4e-5
expect 2 "diameter_m \(--diameter\) = 150 m is out of range" simulate --shape dish --diameter 150
expect 2 "thickness_m \(--thickness\) is missing" simulate --shape dish --youngs-modulus 2e11 --width 0.012
expect 2 "the rigidity is given twice" simulate --shape dish --flexural-rigidity 1e-3 --youngs-modulus 2e11 --width 0.012 --thickness 1e-4
expect 2 "k_bend and the ring's flexural rigidity" simulate --shape dish --k-bend 0.2 --flexural-rigidity 1e-3
expect 2 "needs youngs_modulus_Pa" simulate --shape dish --yield-stress 1e9
expect 2 "unknown ring preset|not a ring preset" simulate --shape dish --ring steel
expect 2 "does not exist" simulate --shape dish --ring "$work/no-ring.json"
# Issue 17: a non-uniform ring, by flags, by a ring file and as the embedded example.
expect 0 "non-uniform \(segments, payloads\): 6.6 g in all" simulate --shape dish --level 3 --segment 0.45:0.55:4:1 --payload 0.5:0.002 --particles 32 --dt 4e-5
segment_flags=$(ring_apex --shape "$work/plain-shape.json" --segment 0.45:0.55:4:1 --payload 0.5:0.002)
segment_named=$(ring_apex --shape "$work/plain-shape.json" --ring ring-paper-servo-battery)
if [[ -n "$segment_flags" && "$segment_flags" == "$segment_named" && "$segment_flags" != "$default" ]]; then
    passed=$((passed + 1)); else failed=$((failed + 1)); echo "FAIL: non-uniform ring: flags $segment_flags, named $segment_named, uniform $default"; fi
expect 2 "--payload 0.5:2g: '2g' is not a number" simulate --shape dish --payload 0.5:2g
expect 2 "--segment 0.1:0.2: expected FROM:TO:RIGIDITY:MASS" simulate --shape dish --segment 0.1:0.2
expect 2 "segments must not overlap" simulate --shape dish --segment 0.1:0.3:2:1 --segment 0.2:0.4:2:1
expect 2 "payloads\[0\].mass_kg = -0.001 must be positive" simulate --shape dish --payload 0.5:-0.001
echo '{"diameter": 0.15}' > "$work/typo-ring.json"
expect 2 "typo-ring.json: ring.diameter: unknown key" simulate --shape dish --ring "$work/typo-ring.json"
expect 0 "above the dish" optimize --problem "$work/ring-optimize.json" --quiet --out "$work/ring-best.json"
if python3 -c "import json,sys; d=json.load(open(sys.argv[1])); sys.exit(0 if d['ring']['diameter_m'] == 0.12 else 1)" "$work/ring-best.json" &&
   [[ $(ring_apex --shape "$work/ring-best.json") != $(ring_apex --shape "$work/ring-best.json" --ring paper) ]]; then
    passed=$((passed + 1)); else failed=$((failed + 1)); echo "FAIL: an optimum on a 120 mm ring does not carry its ring"; fi

expect 2 "a robust problem takes its ring with its constants from its fit" optimize --problem optimize-robust-level3 --diameter 0.15
# Issue 17: the farthest jump at a height, an objective like the others.
python3 - "$work" <<'PY'
import json, sys
small = json.load(open(f"{sys.argv[1]}/small-optimize.json"))
small.update(objective="distance", min_height_m=0.3)
small["shape"]["sines"] = [0.3, 0, 0]
small["variables"][0]["names"] += ["sines[0]", "sines[1]"]
json.dump(small, open(f"{sys.argv[1]}/distance.json", "w"))
PY
expect 0 "distance     the best lands .* sideways at its apex .*held to an apex of 300.0 mm" optimize --problem "$work/distance.json" --quiet
expect 0 '"objective": "distance"' optimize --problem "$work/distance.json" --quiet --json --evals 20
expect 2 "min_height_m: a height to reach is for the distance objective" optimize --problem "$work/small-optimize.json" --min-height 0.3

# Issue 17: traced outlines. The issue's trace (an ellipse, 200 points at even angles, mm,
# clockwise) is refused as a file of particles with what to do, and taken with --resample; the
# same outline in metres and counterclockwise gives the same jump; bad outlines say what is wrong.
mkdir -p "$work/traces"
python3 - "$work/traces" <<'PY'
import math, sys
work = sys.argv[1]
def write(name, points, header="x,y"):
    with open(f"{work}/{name}", "w") as f:
        f.write(header + "\n")
        f.writelines(f"{x!r},{y!r}\n" for x, y in points)
n, a, b = 200, 57.5, 42.6  # perimeter 316.2 mm: within 2 % of pi 100 mm
cw = [(a * math.cos(-2 * math.pi * k / n), b * math.sin(-2 * math.pi * k / n)) for k in range(n)]
write("issue.csv", cw)
write("issue-m-ccw.csv", [(x / 1000, y / 1000) for x, y in [cw[0]] + cw[:0:-1]])
circle = lambda r, m: [(r * math.cos(2 * math.pi * k / m), r * math.sin(2 * math.pi * k / m)) for k in range(m)]
write("open.csv", circle(50, 400)[:300])
write("eight.csv", [(50 * math.sin(t), 30 * math.sin(2 * t)) for t in (2 * math.pi * (k + 0.5) / 400 for k in range(400))])
write("seven.csv", circle(50, 7))
write("big.csv", circle(60, 1000))
with open(f"{work}/nan.csv", "w") as f:
    f.write("x,y\n" + "".join(f"{x},{y}\n" for x, y in circle(50, 20)) + "nan,1\n")
with open(f"{work}/data.csv", "w") as f:  # the outline's path is relative to the data file
    f.write("shape,level,height_mm,units\nissue.csv,,300,mm\ndish,1,560,\n")
PY
t=$work/traces
expect 2 "perimeter is .* millimetres\? \(--units mm\)" simulate --shape "$t/issue.csv"
expect 2 "must be l .*--resample" simulate --shape "$t/issue.csv" --units mm
expect 2 "has 200 .*--resample" simulate --shape "$t/issue.csv" --units mm --particles 64
expect 0 "note: the outline ran clockwise: turned round" simulate --shape "$t/issue.csv" --resample --units mm --json
expect 0 '"max_distance_m"' simulate --shape "$t/issue.csv" --resample --units mm --json
expect 0 "resampled +200 points \(200 distinct, clockwise, turned round\) to 64 particles" simulate --shape "$t/issue.csv" --resample --units mm
expect 0 "stored energy [0-9.e-]+ J" simulate --shape "$t/issue.csv" --resample --units mm --smooth 5e-4 --particles 32
if python3 - "$ringjump" "$t" <<'PY'
import json, subprocess, sys
rj, t = sys.argv[1], sys.argv[2]
def run(*args):
    return json.loads(subprocess.run([rj, "simulate", "--resample", "--json", *args], check=True,
                                     capture_output=True, text=True).stdout)
mm, m = run("--shape", f"{t}/issue.csv", "--units", "mm"), run("--shape", f"{t}/issue-m-ccw.csv")
assert mm["resample"]["direction"] == "clockwise, turned round" and m["resample"]["direction"] == "counterclockwise"
# The same points to rounding (1e-3 is not exact in binary): the same jump to 1e-9.
assert abs(mm["apex_height_m"] - m["apex_height_m"]) <= 1e-9 * m["apex_height_m"], (mm["apex_height_m"], m["apex_height_m"])
assert mm["apex_height_m"] > mm["start_height_m"] and 0 < mm["resample"]["max_distance_m"] < 1e-3
assert abs(mm["resample"]["stored_energy_J"] - mm["stored_energy_J"]) < 1e-12
PY
then passed=$((passed + 1)); else failed=$((failed + 1)); echo "FAIL: the outline in mm clockwise and in m counterclockwise jump differently"; fi
expect 2 "--units: cm not in" simulate --shape "$t/issue.csv" --resample --units cm
expect 2 "smoothing applies to a resampled outline \(add --resample\)" simulate --shape "$t/issue.csv" --units mm --smooth 1e-3
expect 2 "resample, units and smooth apply to a file of coordinates" simulate --shape dish --resample
expect 2 "open.csv: not a closed outline" simulate --shape "$t/open.csv" --resample --units mm
expect 2 "eight.csv: the outline crosses itself" simulate --shape "$t/eight.csv" --resample --units mm
expect 2 "seven.csv: 7 points; an outline needs at least 8" simulate --shape "$t/seven.csv" --resample --units mm
expect 2 "nan.csv:22: 'nan,1' is not a pair of finite numbers" simulate --shape "$t/nan.csv" --resample --units mm
expect 2 "big.csv: the outline's perimeter is 376.99.* \(--diameter 0.12\)" simulate --shape "$t/big.csv" --resample --units mm
expect 0 "issue.csv" calibrate --data "$t/data.csv" --params b_bend --particles 32 --dt 4e-5 --no-cv --max-iterations 1 --quiet
printf 'shape,level,height_mm,units\nissue.csv,1,300,mm\n' > "$t/energy.csv"
expect 2 "energy.csv:2: an outline .* fixes its own stored energy" calibrate --data "$t/energy.csv" --no-cv
printf 'shape,level,height_mm,units\ndish,1,300,mm\n' > "$t/units.csv"
expect 2 "units.csv:2: column units: 'mm' is for an outline" calibrate --data "$t/units.csv" --no-cv
expect 0 "nominal" predict --shape "$t/issue.csv" --resample --units mm --particles 32 --dt 4e-5 --constants "$work/fit.json" --samples 2

# Outputs never destroy an input or a device (issue 37): an output that is an input, however
# spelt (./, a symlink, a hard link), is refused before any work (exit 2) and the input left as
# it was; a device at an output is written through (a full one: exit 4 with the reason, the link
# to it kept); a socket is refused before the work.
same_kept() { if cmp -s "$1" "$2"; then passed=$((passed + 1)); else failed=$((failed + 1)); echo "FAIL: $1 was changed"; fi; }
cp "$work/dish.csv" "$work/dish.before"
expect 2 "--save '.*/\./dish.csv' is the same file as --data" calibrate --data "$work/dish.csv" --save "$work/./dish.csv" --no-cv
same_kept "$work/dish.csv" "$work/dish.before"
cp "$small" "$work/small.before"
ln -s "$small" "$work/small-link.json"
ln "$small" "$work/small-hard.json"
expect 2 "--out '.*small-link.json' is the same file as --problem" optimize --problem "$small" --out "$work/small-link.json" --quiet
expect 2 "--trace '.*small-hard.json' is the same file as --problem" optimize --problem "$small" --trace "$work/small-hard.json" --quiet
expect 2 "--checkpoint '.*small-hard.json' is the same file as --problem" optimize --problem "$small" --checkpoint "$work/small-hard.json" --quiet
cp "$work/ck.json" "$work/ck.before"
expect 2 "--out '.*/\./ck.json' is the same file as --checkpoint" optimize --problem "$small" --checkpoint "$work/ck.json" --out "$work/./ck.json" --quiet
same_kept "$small" "$work/small.before"
same_kept "$work/ck.json" "$work/ck.before"
cp "$work/study-lin.json" "$work/study-lin.before"
expect 2 "--export-design .* is the same file as --study" sensitivity --study "$work/study-lin.json" --export-design "$work/study-lin.json"
same_kept "$work/study-lin.json" "$work/study-lin.before"
cp "$work/payload-shape.json" "$work/payload-shape.before"
expect 2 "--out .* is the same file as --shape" fit-threads --shape "$work/payload-shape.json" --level 1 --out "$work/payload-shape.json"
same_kept "$work/payload-shape.json" "$work/payload-shape.before"
mkdir "$work/full" && ln -s /dev/full "$work/full/series.csv"
expect 4 "series.csv': No space left on device" simulate --shape oval --level 1 --record "$work/full" --record-every 100
if [[ -L "$work/full/series.csv" ]]; then passed=$((passed + 1)); else failed=$((failed + 1)); echo "FAIL: the link to /dev/full was replaced"; fi
python3 -c 'import socket, sys; socket.socket(socket.AF_UNIX).bind(sys.argv[1])' "$work/socket"
expect 4 "--out '.*socket': is a socket" optimize --problem "$small" --out "$work/socket" --quiet

echo "$passed passed, $failed failed"
[[ $failed -eq 0 ]]
