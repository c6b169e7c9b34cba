#!/usr/bin/env bash
# optimize, calibrate, predict and sensitivity on 2 MPI ranks give the numbers of one process,
# printed once; an input error is said once with its exit code; a batch item that fails on one
# rank is an error naming that rank, not a hang (tests/batch_check.cpp).
# Usage: mpi_test.sh PATH/TO/ringjump PATH/TO/ringjump_batch_check [MPIRUN]
set -u
ringjump=$1 batch_check=$2 mpirun=${3:-mpirun}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
passed=0 failed=0
# One thread per rank: 2 ranks x 1 thread against 1 process x 1 thread.
export OMP_NUM_THREADS=1
mpi() { timeout 120 "$mpirun" --allow-run-as-root --oversubscribe -np 2 "$@"; }
pass() { passed=$((passed + 1)); }
fail() { failed=$((failed + 1)); echo "FAIL: $*"; }

# same NAME ONE TWO [KEY...]: the two --json outputs hold the same numbers (wall times, made_by
# and the KEYs left out), and TWO is one document (one copy printed).
same() {
    if python3 - "$2" "$3" "${@:4}" <<'PY'
import json, sys
def strip(x):
    if isinstance(x, dict):
        return {k: strip(v) for k, v in x.items() if k not in ["made_by"] + sys.argv[3:] and "wall" not in k}
    if isinstance(x, list):
        return [strip(v) for v in x]
    return x
one, two = (json.loads(open(p).read()) for p in sys.argv[1:3])  # one document each, or fail
assert strip(one) == strip(two), "the numbers differ"
PY
    then pass; else fail "$1: 1 process and 2 ranks differ, or 2 ranks printed more than one copy"; fi
}

# optimize: CMA-ES generations over the ranks, the polish on each; --out and --trace written once.
cat > "$work/small.json" <<'JSON'
{"objective": "height", "level": 1, "particles": 32,
 "shape": {"basis": "fourier", "cosines": [-1, 0, 0], "sines": [0, 0, 0]},
 "variables": [{"names": ["cosines[1]", "cosines[2]"], "lower": -1, "upper": 1}],
 "search": {"global": "cmaes", "local": "bobyqa", "evaluations": 40, "starts": 2, "seed": 3},
 "simulation": {"dt_s": 4e-5}}
JSON
"$ringjump" optimize --problem "$work/small.json" --quiet --json --out "$work/one.json" > "$work/opt1.json"
mpi "$ringjump" optimize --problem "$work/small.json" --quiet --json --out "$work/two.json" \
    --trace "$work/two.csv" --checkpoint "$work/two.ckpt" > "$work/opt2.json"
same optimize "$work/opt1.json" "$work/opt2.json"
if [[ -s $work/two.json && -s $work/two.csv && -s $work/two.ckpt ]] &&
   [[ $(grep -c . "$work/two.csv") -eq $((1 + $(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['evaluations'])" "$work/opt2.json"))) ]]; then
    pass; else fail "optimize on 2 ranks: --out, --trace or --checkpoint missing, or the trace doubled"; fi
# The summary, once.
mpi "$ringjump" optimize --problem "$work/small.json" --quiet > "$work/opt2.txt"
if [[ $(grep -c '^problem ' "$work/opt2.txt") -eq 1 ]]; then pass; else fail "optimize summary printed $(grep -c '^problem ' "$work/opt2.txt") times"; fi
# Resumed from the 2 ranks' checkpoint on one process: the same search, nothing new.
"$ringjump" optimize --problem "$work/small.json" --quiet --json --checkpoint "$work/two.ckpt" > "$work/resumed.json"
if python3 -c "import json,sys; a=json.load(open(sys.argv[1])); assert a['new_evaluations'] == 0, a['new_evaluations']" "$work/resumed.json"; then
    same "optimize resumed" "$work/opt1.json" "$work/resumed.json" new_evaluations; else fail "the 2 ranks' checkpoint does not resume on one process"; fi

# Interrupted on 2 ranks (every rank stops together, exit 130), resumed on 2: the same search.
out=$(mpi "$ringjump" optimize --problem "$work/small.json" --quiet --checkpoint "$work/ck.json" --interrupt-after 30 2>&1)
code=$?
if [[ $code -eq 130 && $(grep -c "run the same command again" <<<"$out") -eq 1 ]]; then pass; else
    fail "optimize interrupted on 2 ranks: exit $code: $out"; fi
mpi "$ringjump" optimize --problem "$work/small.json" --quiet --json --checkpoint "$work/ck.json" > "$work/resumed2.json"
same "optimize interrupted and resumed on 2 ranks" "$work/opt1.json" "$work/resumed2.json" new_evaluations
# An output that cannot be written (rank 0's alone to meet): exit 4 on every rank, said once.
out=$(mpi "$ringjump" optimize --problem "$work/small.json" --quiet --trace "$work/small.json/t.csv" 2>&1)
code=$?
if [[ $code -eq 4 && $(grep -c -- "--trace '$work/small.json/t.csv'" <<<"$out") -eq 1 ]]; then pass; else
    fail "an output error on 2 ranks: exit $code: $out"; fi

# calibrate: a Jacobian's setups x rows over the ranks.
printf 'shape,level,height_mm\ndish,1,570\ndish,3,1180\ncap,2,410\n' > "$work/heights.csv"
cal=(calibrate --data "$work/heights.csv" --params b_bend,b_ground --particles 32 --dt 4e-5 --no-cv
     --max-iterations 2 --quiet --json)
"$ringjump" "${cal[@]}" > "$work/cal1.json"
mpi "$ringjump" "${cal[@]}" > "$work/cal2.json"
same calibrate "$work/cal1.json" "$work/cal2.json"

# predict: the posterior's draws over the ranks.
echo '{"constants": {"b_bend": 4e-5}, "shapes": {"dish": {"width": 0.06}},
  "posterior": {"parameters": ["b_bend", "dish.width"], "covariance_log": [[0.09, 0.01], [0.01, 0.004]]}}' > "$work/fit.json"
pre=(predict --shape dish --level 1 --particles 32 --dt 4e-5 --constants "$work/fit.json" --samples 8 --seed 3 --json)
"$ringjump" "${pre[@]}" > "$work/pre1.json"
mpi "$ringjump" "${pre[@]}" > "$work/pre2.json"
same predict "$work/pre1.json" "$work/pre2.json"

# sensitivity: a run's rows over the ranks; the files are rank 0's and the same bytes.
cat > "$work/study.json" <<'JSON'
{"description": "test", "shape": "cup", "level": 1, "particles": 32, "dt_s": 4e-5,
 "method": "morris", "trajectories": 2, "levels": 4, "seed": 2,
 "parameters": [{"name": "b_bend", "lower": 1e-5, "upper": 4e-5, "log": true},
                {"name": "bumps[0].width", "lower": 0.05, "upper": 0.06}]}
JSON
"$ringjump" sensitivity --study "$work/study.json" --results "$work/sens1" --quiet --json > "$work/sens1.json"
mpi "$ringjump" sensitivity --study "$work/study.json" --results "$work/sens2" --quiet --json > "$work/sens2.json"
same sensitivity "$work/sens1.json" "$work/sens2.json"
if cmp -s "$work/sens1/study.csv" "$work/sens2/study.csv"; then pass; else fail "sensitivity's rows differ on 2 ranks"; fi

# An input error: said once, exit code 2 from mpirun.
out=$(mpi "$ringjump" predict --shape blob --constants "$work/fit.json" --samples 4 2>&1)
code=$?
if [[ $code -eq 2 && $(grep -c "unknown shape 'blob'" <<<"$out") -eq 1 ]]; then pass; else
    fail "an input error on 2 ranks: exit $code, said $(grep -c "unknown shape 'blob'" <<<"$out") times: $out"; fi

# A command that does not spread over ranks is refused, not run twice.
out=$(mpi "$ringjump" simulate --shape dish --level 1 --particles 32 2>&1)
code=$?
if [[ $code -eq 2 && $(grep -c "simulate: runs on one process" <<<"$out") -eq 1 ]]; then pass; else
    fail "simulate on 2 ranks: exit $code: $out"; fi

# A failing item on rank 1: every rank throws the error naming it (a hang would time out).
out=$(mpi "$batch_check" 2>&1)
code=$?
if [[ $code -eq 0 ]] && grep -q "batch_check: ok on 2 ranks" <<<"$out"; then pass; else fail "batch_check: exit $code: $out"; fi

echo "$passed passed, $failed failed"
[[ $failed -eq 0 ]]
