# Sourced by the install tests: a private work folder, removed on exit (on failure too), fail(),
# and the build tree installed into $work/prefix.   Usage: . common.sh BUILD_DIR NAME
build=$1
work=$(mktemp -d "${TMPDIR:-/tmp}/armsim-$2.XXXXXX")
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
cmake --install "$build" --prefix "$work/prefix" > "$work/install.log"
