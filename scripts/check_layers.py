#!/usr/bin/python3
"""Checks every #include in armsim's layers and front ends against the layers CMakeLists.txt declares.

    check_layers.py LAYERS_JSON SOURCE_ROOT

LAYERS_JSON is BUILD/layers.json, written by CMake from the armsim_layer(NAME LAYERS ... OWNS ...)
and armsim_front_end(...) calls, so those calls stay the only record of the layering. Problems:
  - a layer includes a header of a layer it neither declares nor reaches through the layers it
    declares (directly or transitively), or a front end's file;
  - a front end includes another front end's file;
  - <armsim/X/...> where X is no layer;
  - a file includes an external header another layer or front end OWNS;
  - a layer declares a layer none of its files includes (the declaration would overstate it);
  - a C++ file under src/ or controllers/ belongs to no declared layer or front end.
Each is printed as FILE:LINE: message; the exit status is 1 if there is any, else 0.
Standard library only: the test runs it with whatever python3 the build found.
"""

import json
import os
import re
import sys

CPP_SUFFIXES = (".h", ".hh", ".hpp", ".cc", ".cpp", ".cxx", ".inc")
INCLUDE = re.compile(r'^\s*#\s*include\s*([<"])([^>"]+)[>"]')


def includes_of(path):
    """(line number, '<' or '"', name) of each #include outside /* */ comments."""
    found = []
    in_comment = False
    with open(path, encoding="utf-8", errors="replace") as f:
        for number, line in enumerate(f, start=1):
            code = ""
            rest = line
            while rest:
                if in_comment:
                    end = rest.find("*/")
                    if end < 0:
                        rest = ""
                    else:
                        in_comment, rest = False, rest[end + 2:]
                else:
                    start = rest.find("/*")
                    line_comment = rest.find("//")
                    if start < 0 or (0 <= line_comment < start):
                        code += rest
                        rest = ""
                    else:
                        code, rest, in_comment = code + rest[:start], rest[start + 2:], True
            match = INCLUDE.match(code)
            if match:
                found.append((number, match.group(1), match.group(2).strip()))
    return found


def cpp_files(directory):
    for parent, dirs, files in os.walk(directory):
        dirs.sort()
        for name in sorted(files):
            if name.endswith(CPP_SUFFIXES):
                yield os.path.join(parent, name)


def closures(units):
    """Layer name -> every layer it may use: the ones it declares and, recursively, theirs."""
    reach = {}
    for unit in units:
        if unit["kind"] != "layer":
            continue
        below = set()
        for name in unit["layers"]:
            below.add(name)
            below |= reach.get(name, set())
        reach[unit["name"]] = below
    return reach


def check(units, root):
    problems = []  # (file, line, message)
    layers = {u["name"]: u for u in units if u["kind"] == "layer"}
    by_dir = {os.path.normpath(u["dir"]): u for u in units}
    reach = closures(units)
    owners = {}
    for unit in units:
        for prefix in unit["owns"]:
            owners[prefix] = unit["name"]

    for unit in units:
        for name in unit["layers"]:
            if name not in layers:
                problems.append(("CMakeLists.txt", 0, f"{unit['name']} declares LAYERS {name}, which is no layer"))

    def unit_at(rel_path):
        parts = rel_path.split("/")
        for depth in range(len(parts), 0, -1):
            unit = by_dir.get("/".join(parts[:depth]))
            if unit:
                return unit
        return None

    def owner_of(name):
        head = name.split("/", 1)[0]
        return owners.get(name, owners.get(head))

    def describe(unit):
        return ("layer " if unit["kind"] == "layer" else "front end ") + unit["name"]

    files_checked = includes_checked = 0
    used = {name: set() for name in layers}  # layer -> layers its files include directly
    for unit in units:
        directory = os.path.join(root, unit["dir"])
        if not os.path.isdir(directory):
            problems.append(("CMakeLists.txt", 0, f"{describe(unit)}: no folder {unit['dir']}"))
            continue
        for path in cpp_files(directory):
            rel = os.path.relpath(path, root).replace(os.sep, "/")
            if unit_at(rel) is not unit:
                continue  # a nested folder declared as its own unit
            files_checked += 1
            for line, delimiter, name in includes_of(path):
                includes_checked += 1
                target = None
                normal = os.path.normpath(name).replace(os.sep, "/")
                if normal.startswith("armsim/"):
                    layer_name = normal.split("/")[1]
                    target = layers.get(layer_name)
                    if target is None:
                        problems.append((rel, line, f"{describe(unit)} includes <{name}>, but there is no layer {layer_name}"))
                        continue
                elif delimiter == '"':
                    beside = os.path.normpath(os.path.join(os.path.dirname(rel), name)).replace(os.sep, "/")
                    target = unit_at(beside)
                    if not os.path.exists(os.path.join(root, beside)):
                        target = target if target is unit else None  # a generated or external header
                if target is None:
                    owner = owner_of(name)
                    if owner is not None and owner != unit["name"]:
                        problems.append((rel, line, f"{describe(unit)} includes <{name}>, which only {owner} may include "
                                                    f"(OWNS in CMakeLists.txt)"))
                    continue
                if target is unit:
                    continue
                if target["kind"] == "front_end":
                    problems.append((rel, line, f"{describe(unit)} includes \"{name}\" of {describe(target)}: "
                                                f"nothing may include a front end's files"))
                elif unit["kind"] == "layer":
                    used[unit["name"]].add(target["name"])
                    if target["name"] not in reach[unit["name"]]:
                        allowed = ", ".join(sorted(reach[unit["name"]])) or "none"
                        problems.append((rel, line, f"layer {unit['name']} includes {delimiter}{name}"
                                                    f"{'>' if delimiter == '<' else delimiter} of layer {target['name']}, "
                                                    f"which {unit['name']} does not declare, directly or through its "
                                                    f"layers (it may use: {allowed})"))

    for name, unit in layers.items():
        for declared in unit["layers"]:
            if declared in layers and declared not in used[name]:
                problems.append(("CMakeLists.txt", 0, f"layer {name} declares LAYERS {declared}, but no file in "
                                                      f"{unit['dir']} includes a header of {declared}"))

    # A folder nobody declared would escape the check (and the build).
    for top in ("src", "controllers"):
        for path in cpp_files(os.path.join(root, top)):
            rel = os.path.relpath(path, root).replace(os.sep, "/")
            if unit_at(rel) is None:
                problems.append((rel, 0, "belongs to no layer or front end declared in CMakeLists.txt"))
    return problems, files_checked, includes_checked


def main(argv):
    if len(argv) != 3:
        sys.stderr.write(__doc__)
        return 2
    with open(argv[1], encoding="utf-8") as f:
        units = json.load(f)
    problems, files, includes = check(units, argv[2])
    for file, line, message in sorted(problems):
        print(f"{file}:{line}: {message}" if line else f"{file}: {message}")
    layers = sum(1 for u in units if u["kind"] == "layer")
    if problems:
        print(f"layers: {len(problems)} problem(s) in {files} files")
        return 1
    print(f"layers: {files} files, {includes} includes, all within the {layers} layers' declarations")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
