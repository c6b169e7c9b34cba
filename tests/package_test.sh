#!/usr/bin/env bash
# Installs ringjump from BUILD_DIR into a temporary prefix and moves the prefix (an installed
# copy is relocatable); builds tests/package, copied out of the tree, against it with
# find_package(ringjump) and `#include <ringjump/...>`; runs it and checks its dish height
# against `ringjump simulate`; runs the installed program, which finds its figure scripts beside
# it in share/ringjump/.
# Usage: package_test.sh BUILD_DIR SOURCE_DIR RINGJUMP
set -euo pipefail
build=$1 source=$2 ringjump=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/installed" >/dev/null
mv "$work/installed" "$work/prefix"
[[ -f $work/prefix/include/ringjump/sim/run/simulate.hpp && -f $work/prefix/include/ringjump/sim/model/version.hpp ]]
[[ ! -e $work/prefix/include/simulate.hpp ]]
cp -r "$source/tests/package" "$work/user-src"
cmake -S "$work/user-src" -B "$work/user" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/user" >/dev/null
read -r dish oval version < <("$work/user/user")
expected=$("$ringjump" simulate --shape dish --level 3 --json | python3 -c \
    "import json, sys; print(repr(json.load(sys.stdin)['apex_height_m']))")
python3 - "$dish" "$expected" "$oval" <<'PY'
import sys
dish, expected, oval = (float(x) for x in sys.argv[1:4])
assert dish == expected, (dish, expected)
assert oval > 1.5, oval  # the oval at level 3 jumps about 1.56 m
print(f"outside project: dish {dish} m (same as ringjump simulate), oval objective {oval} m")
PY
# The installed program: the same version as the library it came with, and its figure scripts.
[[ $("$work/prefix/bin/ringjump" --version) == "ringjump $version, commit "* ]]
for script in render.py plot_calibration.py plot_reproduction.py plot_sensitivity.py plot_work_precision.py; do
    [[ -f $work/prefix/share/ringjump/$script ]]
done
"$work/prefix/bin/ringjump" render --shape cap --level 1 --record-every 400 --out "$work/render" --quiet
[[ -s $work/render/strip.png ]]
echo "installed program: $("$work/prefix/bin/ringjump" --version); render drew from share/ringjump"
