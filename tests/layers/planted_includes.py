#!/usr/bin/python3
"""The include check fails on what it exists to catch: copies src/ and controllers/ to a temporary
tree, plants one bad include (or declaration) at a time, and expects check_layers.py to fail with a
line naming the file, the line and the layers involved; the untouched copy, and an include inside a
block comment, must pass. A case that passes when it should fail fails this test.

    planted_includes.py CHECK_LAYERS_PY LAYERS_JSON SOURCE_ROOT
"""

import json
import os
import shutil
import subprocess
import sys
import tempfile

CPP_SUFFIXES = (".h", ".hh", ".hpp", ".cc", ".cpp", ".cxx", ".inc")


def copy_sources(root, into):
    def not_cpp(directory, names):
        return [n for n in names if not os.path.isdir(os.path.join(directory, n)) and not n.endswith(CPP_SUFFIXES)]
    for top in ("src", "controllers"):
        shutil.copytree(os.path.join(root, top), os.path.join(into, top), ignore=not_cpp)


def run_checker(checker, manifest, root):
    done = subprocess.run([sys.executable, checker, manifest, root], capture_output=True, text=True)
    return done.returncode, done.stdout + done.stderr


def plant(tree, rel, line, text):
    """Inserts `text` before line `line` (1-based) of tree/rel; returns the original bytes."""
    path = os.path.join(tree, rel)
    with open(path, encoding="utf-8") as f:
        original = f.read()
    lines = original.splitlines(keepends=True)
    if line - 1 > len(lines):
        raise SystemExit(f"{rel} has fewer than {line - 1} lines: the case needs another file")
    lines.insert(line - 1, text + "\n")
    with open(path, "w", encoding="utf-8") as f:
        f.write("".join(lines))
    return original


def main(argv):
    if len(argv) != 4:
        sys.stderr.write(__doc__)
        return 2
    checker, manifest, root = argv[1:]
    with open(manifest, encoding="utf-8") as f:
        units = json.load(f)
    failures = 0
    with tempfile.TemporaryDirectory(prefix="armsim-layers.") as tree:
        copy_sources(root, tree)
        status, output = run_checker(checker, manifest, tree)
        if status != 0:
            print(f"FAIL: the unchanged copy does not pass, so no case below would mean anything:\n{output}")
            return 1

        # (what, file, line, planted text, words that must all appear on one line of the output;
        #  none: the check must pass)
        cases = [
            ("an upward include", "src/core/units.cc", 2, "#include <armsim/render/render.h>",
             ["src/core/units.cc:2:", "layer core", "layer render"]),
            ("a relative include into a layer it does not declare", "src/neural/neural_model.h", 2,
             '#include "../scene/scene.h"', ["src/neural/neural_model.h:2:", "layer neural", "layer scene"]),
            ("a layer reached by no declared layer (training uses scene and neural, not controllers)",
             "src/training/training_data.cc", 2, "#include <armsim/controllers/controller.h>",
             ["src/training/training_data.cc:2:", "layer training", "layer controllers"]),
            ("a dotted path out of a declared layer", "src/task/path.h", 2,
             "#include <armsim/config/../sim/metrics.h>", ["src/task/path.h:2:", "layer task", "layer sim"]),
            ("a header config owns", "src/sim/simulation.cc", 2, "#include <toml++/toml.h>",
             ["src/sim/simulation.cc:2:", "layer sim", "only config"]),
            ("a front end's file", "src/render/render.cc", 2, '#include "../cli/commands.h"',
             ["src/render/render.cc:2:", "layer render", "front end cli"]),
            ("no such layer", "src/python/module.cc", 2, "#include <armsim/planner/planner.h>",
             ["src/python/module.cc:2:", "front end python", "no layer planner"]),
            ("an include inside a block comment", "src/core/units.cc", 2,
             "/* e.g.\n#include <armsim/render/render.h>\n*/", None),
        ]
        for what, rel, line, text, expected in cases:
            original = plant(tree, rel, line, text)
            status, output = run_checker(checker, manifest, tree)
            with open(os.path.join(tree, rel), "w", encoding="utf-8") as f:
                f.write(original)
            if expected is None:
                ok = status == 0
            else:
                ok = status == 1 and any(all(w in l for w in expected) for l in output.splitlines())
            print(f"{'ok' if ok else 'FAIL'}: {what} ({rel}:{line})")
            if not ok:
                failures += 1
                print(f"  expected {'a pass' if expected is None else expected}; exit {status}, output:\n{output}")

        # Declarations: one the layer's files do not bear out, and a folder no layer declares.
        overstated = [dict(u, layers=u["layers"] + ["task"]) if u["name"] == "neural" else u for u in units]
        bad_manifest = os.path.join(tree, "layers.json")
        with open(bad_manifest, "w", encoding="utf-8") as f:
            json.dump(overstated, f)
        os.makedirs(os.path.join(tree, "src", "planner"))
        with open(os.path.join(tree, "src", "planner", "planner.cc"), "w", encoding="utf-8") as f:
            f.write("#include <armsim/core/errors.h>\n")
        status, output = run_checker(checker, bad_manifest, tree)
        for what, words in [("a declared layer nothing includes", ["layer neural declares LAYERS task"]),
                            ("an undeclared folder", ["src/planner/planner.cc", "no layer or front end"])]:
            ok = status == 1 and any(all(w in l for w in words) for l in output.splitlines())
            print(f"{'ok' if ok else 'FAIL'}: {what}")
            if not ok:
                failures += 1
                print(f"  expected {words}; exit {status}, output:\n{output}")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
