#!/usr/bin/env bash
# Installs ringjump from BUILD_DIR into a temporary prefix, builds tests/package against it with
# find_package(ringjump), runs it, and checks its dish height against `ringjump simulate`.
# Usage: package_test.sh BUILD_DIR SOURCE_DIR RINGJUMP
set -euo pipefail
build=$1 source=$2 ringjump=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cmake --install "$build" --prefix "$work/prefix" >/dev/null
cmake -S "$source/tests/package" -B "$work/user" -G Ninja -DCMAKE_BUILD_TYPE=Release \
    -DCMAKE_PREFIX_PATH="$work/prefix" >/dev/null
cmake --build "$work/user" >/dev/null
read -r dish oval < <("$work/user/user")
expected=$("$ringjump" simulate --shape dish --level 3 --json | python3 -c \
    "import json, sys; print(repr(json.load(sys.stdin)['apex_height_m']))")
python3 - "$dish" "$expected" "$oval" <<'PY'
import sys
dish, expected, oval = (float(x) for x in sys.argv[1:4])
assert dish == expected, (dish, expected)
assert oval > 1.5, oval  # the oval at level 3 jumps about 1.56 m
print(f"outside project: dish {dish} m (same as ringjump simulate), oval objective {oval} m")
PY
