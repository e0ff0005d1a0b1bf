#!/usr/bin/env bash
# An installed armsim works on its own: install the build tree into a temporary prefix, copy the
# prefix elsewhere (and stage one with DESTDIR), then from a folder without models/ run
# `armsim list` and a short scene with each copy. Each must find the scenes of its own prefix,
# never the source tree's.   Usage: relocated.sh BUILD_DIR
set -euo pipefail
. "$(dirname "$0")/common.sh" "$1" install
cp -a "$work/prefix" "$work/moved"
rm -rf "$work/prefix"
DESTDIR="$work/staged" cmake --install "$build" --prefix /opt/armsim-test > "$work/staged.log"
mkdir "$work/cwd"
cd "$work/cwd"
status=0
for root in "$work/moved" "$work/staged/opt/armsim-test"; do
  exe="$root/bin/armsim"
  "$exe" --version | grep -q '^armsim [0-9]' || { echo "FAIL: $exe --version"; status=1; }
  listing=$("$exe" list)
  # Every scene it lists lies under its own prefix.
  scenes=$(printf '%s\n' "$listing" | grep -c "($root/share/armsim/models/scenes/" || true)
  others=$(printf '%s\n' "$listing" | grep '\.toml, ' | grep -vc "($root/share/armsim/" || true)
  if [ "$scenes" -lt 5 ] || [ "$others" -ne 0 ]; then
    echo "FAIL: $exe list: $scenes scenes under its prefix, $others elsewhere"; printf '%s\n' "$listing"; status=1
  fi
  if ! "$exe" run rectangle -c ctc --duration 0.5 --out "$work/run_$(basename "$root")" -q > /dev/null; then
    echo "FAIL: $exe run rectangle"; status=1
  elif [ ! -s "$work/run_$(basename "$root")/summary.json" ]; then
    echo "FAIL: $exe run wrote no summary.json"; status=1
  fi
  # The Python package of that prefix reads that prefix's scenes too (Debian's interpreter).
  pydir=$(find "$root/lib" -maxdepth 3 -type d -name dist-packages | head -n1)
  if [ -n "$pydir" ] && [ -x /usr/bin/python3 ]; then
    found=$(PYTHONPATH="$pydir" /usr/bin/python3 -c 'import armsim; print(armsim.load_scene("rectangle").file)') ||
      { echo "FAIL: import armsim from $pydir"; status=1; }
    case $found in "$root/share/armsim/"*) ;; *) echo "FAIL: the installed module read $found"; status=1 ;; esac
  fi
done
[ $status -eq 0 ] && echo "installed copies (moved, DESTDIR-staged) list their own scenes and run"
exit $status
