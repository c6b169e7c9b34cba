#!/usr/bin/env bash
# The pip install, as the README gives it: a venv of Debian's python3 with its site packages,
# `pip install --no-build-isolation` of the source tree (no network), then the installed
# module, program and figure scripts used from outside the tree, against this build's program.
# Usage: pip_test.sh SOURCE_DIR RINGJUMP
set -euo pipefail
source=$1 ringjump=$2
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
/usr/bin/python3 -m venv --system-site-packages "$work/env"
# A copy of the tree (as a user's download would be), so pip's build leaves the checkout alone.
mkdir -p "$work/src"
(cd "$source" && git ls-files -z | xargs -0 cp --parents -t "$work/src")
# For the commit in --version; a git worktree's .git is a file naming its git directory.
[[ -e $source/.git ]] && cp -r "$source/.git" "$work/src/.git"
(cd "$work/src" && "$work/env/bin/pip" install --no-build-isolation --no-index -q .) \
    >"$work/pip.log" 2>&1 || { tail -40 "$work/pip.log"; exit 1; }
rm -rf "$work/src"  # the install must not need its source tree
cd "$work"
env=$work/env

# The version, from one place: the installed program, the module and this build's program.
installed=$("$env/bin/ringjump" --version)
built=$("$ringjump" --version)
module=$("$env/bin/python" -c "import ringjump; print(ringjump.__version__)")
[[ $installed == "$built" ]] || { echo "installed '$installed', built '$built'"; exit 1; }
[[ $installed == "ringjump $module, commit "* ]] || { echo "program '$installed', module '$module'"; exit 1; }
[[ $("$env/bin/python" -c "import ringjump; print(ringjump.__file__)") == "$env"/* ]]

# The same jump from the installed program, the installed module and this build's program.
height() { "$1" simulate --shape dish --level 3 --json | "$env/bin/python" -c \
    "import json, sys; print(repr(json.load(sys.stdin)['apex_height_m']))"; }
a=$(height "$env/bin/ringjump") b=$(height "$ringjump")
c=$("$env/bin/python" -c "import ringjump; print(repr(ringjump.simulate('dish', level=3)['apex_height_m']))")
[[ $a == "$b" && $a == "$c" ]] || { echo "dish: installed $a, built $b, module $c"; exit 1; }

# The figure scripts found beside the installed program, its source tree gone.
"$env/bin/ringjump" render --shape cap --level 1 --record-every 400 --out "$work/render" --quiet
[[ -s $work/render/strip.png && -s $work/render/shape.png ]]
echo "pip install: ringjump $module; dish $a m from the program, the module and the build; render drew"
