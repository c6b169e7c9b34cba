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
expect 2 "unknown global algorithm 'magic'" optimize --problem "$small" --algorithm magic
expect 2 "no such file or embedded problem" optimize --problem "$work/missing.json"
echo '{"objective": "height", "level": 1, "shape": {"basis": "fourier", "cosines": [-1], "sines": [0]}, "variables": [{"name": "cosines[3]", "lower": -1, "upper": 1}]}' > "$work/badvar.json"
expect 2 "badvar.json: variables: .*cosines\[3\]" optimize --problem "$work/badvar.json"
echo '{"objective": "height", "level": 1,' > "$work/broken.json"
expect 2 "broken.json: not valid JSON" optimize --problem "$work/broken.json"

# calibrate: bad data files are refused with the file, line and what is wrong.
printf 'shape,level\ndish,3\n' > "$work/nocol.csv"
expect 2 "nocol.csv:1: the header has no column 'height_mm'" calibrate --data "$work/nocol.csv"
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
expect 0 "mu\* \[mm\]" sensitivity --study "$work/study-small.json" --results "$work/sens" --quiet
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
expect 2 "expected I/N" sensitivity --study "$work/study-small.json" --shard 3 --results "$work/x"
expect 2 "no such file or embedded study" sensitivity --study nothing-here

# Thread-held shapes: the outcome carries the hold; a layout that needs a thread to push is
# bad input; a thread layout's keys are read strictly.
echo '{"shape": {"basis": "threads", "threads": [{"at": 0.0, "length_ratio": 1}, {"at": 0.42, "length_ratio": 0.8}, {"at": 0.58, "length_ratio": 0.8}]}}' > "$work/threads.json"
expect 0 '"hold".*' simulate --shape "$work/threads.json" --level 2 --json
expect 0 '"tension_N"' simulate --shape "$work/threads.json" --level 2 --json
echo '{"shape": {"basis": "threads", "threads": [{"at": 0.25, "length_ratio": 1}, {"at": 0.75, "length_ratio": 1}, {"at": 0.5, "length_ratio": 40}]}}' > "$work/push.json"
expect 2 'would have to push' simulate --shape "$work/push.json" --level 2
echo '{"shape": {"basis": "threads", "threads": [{"at": 0.1, "length_ratio": 1}, {"at": 0.5, "lenght": 1}]}}' > "$work/typo.json"
expect 2 'shape.threads\[1\].lenght: unknown key' simulate --shape "$work/typo.json"

echo "$passed passed, $failed failed"
[[ $failed -eq 0 ]]
