"""The test suite compiles in CMake's unity batches: several test files form one translation unit,
so two files must not define the same name at file scope (in an anonymous namespace or not).
Where the signatures are equal the build fails; where they differ, a call could silently pick the
other file's overload. This check lists every name defined at file scope in more than one test
file, before the compiler meets it; shared helpers belong in tests/support/.

Usage: check_unity_names.py TESTS_DIR           exit 1 naming each clash, 0 when there is none
       check_unity_names.py --self-test TESTS_DIR  also shows the check fails on a planted clash
"""
import re
import sys
import tempfile
from pathlib import Path

# A definition at column 0: a function (its return type, then name and '('), a type, a constant
# or an alias. Test macros (TEST, TEST_P, INSTANTIATE_...), namespace lines and using-declarations
# (`using test::x;`, which may repeat in one unit) are not definitions.
DEFINITION = re.compile(
    r"^(?:(?:static|inline|constexpr|const|extern|template\s*<[^>]*>)\s+)*"
    r"(?:(?:struct|class|enum(?:\s+class)?)\s+(?P<type>\w+)|using\s+(?P<alias>\w+)\s*="
    r"|[\w:<>,*&\s]+?[\s*&](?P<name>\w+)\s*(?:\(|=|\[|\{|;))")
NOT_NAMES = {"main", "operator"}


def file_scope_names(path):
    names = {}
    depth = 0
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        code = line.split("//")[0]
        # File scope: outside any brace except namespace ones (which this tracks as depth 0).
        if depth == 0 and not code.startswith((" ", "\t", "#", "TEST", "INSTANTIATE", "namespace", "}")):
            m = DEFINITION.match(code)
            if m:
                name = m.group("type") or m.group("alias") or m.group("name")
                if name and name not in NOT_NAMES:
                    names.setdefault(name, number)
        opened = code.count("{") - code.count("}")
        if code.startswith("namespace") or re.match(r"^}\s*//\s*namespace", line):
            continue  # namespace braces do not leave file scope
        depth = max(0, depth + opened)
    return names


def clashes(tests_dir):
    seen = {}
    # The shared helpers (tests/support/) are batched with the tests too.
    for path in sorted(Path(tests_dir).glob("*.cc")) + sorted(Path(tests_dir).glob("support/*.cc")):
        for name, line in file_scope_names(path).items():
            seen.setdefault(name, []).append(f"{path.name}:{line}")
    return {name: places for name, places in seen.items() if len(places) > 1}


def report(found):
    for name, places in sorted(found.items()):
        print(f"'{name}' is defined at file scope in {', '.join(places)}: rename one, or share it from tests/support/")


def main(argv):
    self_test = argv[:1] == ["--self-test"]
    if self_test:
        argv = argv[1:]
    if len(argv) != 1:
        print(__doc__)
        return 2
    found = clashes(argv[0])
    report(found)
    if found:
        return 1
    if self_test:
        with tempfile.TemporaryDirectory() as tmp:
            for stem in ("a", "b"):
                Path(tmp, f"test_{stem}.cc").write_text(
                    "namespace armsim {\nnamespace {\n\nint planted_helper(int x) { return x; }\n\n}  // namespace\n}\n")
            planted = clashes(tmp)
            if set(planted) != {"planted_helper"}:
                print(f"self-test: a clash planted in two files was not found (found {sorted(planted)})")
                return 1
        print("self-test: a name planted in two files is reported")
    count = len(list(Path(argv[0]).glob("*.cc"))) + len(list(Path(argv[0]).glob("support/*.cc")))
    print(f"check_unity_names: no name defined in two test files ({count} files)")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
