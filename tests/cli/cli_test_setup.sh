# Sourced by each CLI test: `source cli_test_setup.sh NAME RIGMPC SOURCE_DIR`. Sets rigmpc and
# source, runs the test in a fresh directory that is removed at exit, and defines fail MESSAGE.
set -u
test_name=$1
rigmpc=$2
source=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
fail() { echo "$test_name: FAIL: $*"; exit 1; }
