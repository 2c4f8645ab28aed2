# Sourced by each CLI test: `source cli_test_setup.sh NAME RIGMPC SOURCE_DIR`. Sets rigmpc and
# source, runs the test in a fresh directory that is removed at exit, and defines fail MESSAGE and
# run_or_fail COMMAND ...
set -u
test_name=$1
rigmpc=$2
source=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
cd "$work" || exit 1
fail() { echo "$test_name: FAIL: $*"; exit 1; }
# COMMAND... with its output in out.txt and err.txt; both shown, and the test failed, if it exits non-zero.
run_or_fail() {
  "$@" > out.txt 2> err.txt
  local rc=$?
  [ $rc -eq 0 ] || { cat out.txt err.txt; fail "$(basename "$1") ${2-} exited $rc"; }
}
