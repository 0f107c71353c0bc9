#!/usr/bin/env bash
# The install README.md describes: `cmake --install BUILD --component python --prefix P`, then
# the package imports from P's site-packages (the user site when P is ~/.local) and works.
#   python/tests/install_test.sh BUILD PYTHON
set -euo pipefail
BUILD=$1
PY=$2
P=$(mktemp -d)
trap 'rm -rf "$P"' EXIT
cmake --install "$BUILD" --component python --prefix "$P" > /dev/null
SITE=$("$PY" -c "import sysconfig; print(sysconfig.get_path('platlib', 'posix_user', {'userbase': '$P'}))")
cd "$P"  # not the source or build tree
PYTHONPATH="$SITE" "$PY" - <<PYEOF
import os, rabrl
assert rabrl.__file__.startswith("$P"), rabrl.__file__
m = rabrl.map_from_labels([[0, 0, 1], [0, 0, 0]], ["grass", "asphalt"])
d = rabrl.demonstration(m, "a", [[0, 0], [1, 1], [2, 1]], world=False)
p = rabrl.learn(m, [d], tau=2.0)
assert len(p.entropies) == 2
print("installed and imported from", os.path.dirname(rabrl.__file__))
PYEOF
