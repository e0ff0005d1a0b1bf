#!/usr/bin/env bash
# The plug-in path as a user takes it: install armsim into a temporary prefix, build the installed
# example (PREFIX/share/armsim/examples/cpp) against the installed CMake package, then run its
# controller beside a built-in one through the installed `armsim compare` and `armsim render`.
# Usage: plugin_example.sh BUILD_DIR
set -euo pipefail
. "$(dirname "$0")/common.sh" "$1" plugin
cp -a "$work/prefix/share/armsim/examples/cpp" "$work/example"
cmake -S "$work/example" -B "$work/example-build" -DCMAKE_PREFIX_PATH="$work/prefix" > "$work/configure.log" 2>&1 ||
  { cat "$work/configure.log"; fail "the example does not configure against the installed package"; }
cmake --build "$work/example-build" > "$work/build.log" 2>&1 || { cat "$work/build.log"; fail "the example does not build"; }
plugin="$work/example-build/libgravity_pd.so"
[ -f "$plugin" ] || fail "no $plugin"
exe="$work/prefix/bin/armsim"
cd "$work"
"$exe" list --plugin "$plugin" | grep -q "^  gravity-pd .*(plug-in $plugin)" || fail "armsim list does not show the plug-in's controller"
"$exe" compare rectangle --controllers ctc,gravity-pd --plugin "$plugin" --duration 3 -q --out cmp > compare.txt ||
  { cat compare.txt; fail "armsim compare with the plug-in"; }
grep -q '| ctc | gravity-pd |' compare.txt || { cat compare.txt; fail "the comparison table has no gravity-pd column"; }
ls cmp/figures/*.png > /dev/null 2>&1 || fail "compare drew no figures"
"$exe" render rectangle --controllers ctc,gravity-pd --plugin "$plugin" --duration 0.5 --width 320 --height 240 -q \
  --out video.mp4 > render.txt 2>&1 || { cat render.txt; fail "armsim render with the plug-in"; }
[ -s video.mp4 ] || fail "render wrote no video"
echo "the installed example plug-in builds against the package and runs through compare and render"
