"""The README and docs/: the README's shape, the copied tables against their generated sources,
and the relative links. Each check is also fed a doctored copy, to show that it fails."""
import importlib.machinery
import importlib.util
import os
import re
import shutil
import subprocess

import pytest

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
SCRIPT = os.path.join(ROOT, "scripts", "docs-tables")
README_MAX_LINES = 200
FIRST_COMMANDS = ["scripts/demo", "scripts/test"]


def load_docs_tables():
    loader = importlib.machinery.SourceFileLoader("docs_tables", SCRIPT)
    spec = importlib.util.spec_from_loader("docs_tables", loader)
    module = importlib.util.module_from_spec(spec)
    loader.exec_module(module)
    return module


docs_tables = load_docs_tables()
read_source = docs_tables.reader(ROOT)


def read(path):
    with open(path, encoding="utf-8") as f:
        return f.read()


def readme_problems(text):
    """What is wrong with a README's shape: its length and its first code block."""
    problems = []
    lines = text.splitlines()
    if len(lines) > README_MAX_LINES:
        problems.append(f"{len(lines)} lines, more than {README_MAX_LINES}")
    content = [line for line in lines if line.strip()]
    if not content or not content[0].startswith("# "):
        problems.append("the first line is not the title")
    if len(content) < 2 or not content[1].startswith("```"):
        problems.append("the first thing after the title is not a code block")
        return problems
    block = []
    for line in content[2:]:
        if line.startswith("```"):
            break
        block.append(line)
    commands = [line.split("#")[0].strip() for line in block]
    if commands != FIRST_COMMANDS:
        problems.append(f"the first code block runs {commands}, not {FIRST_COMMANDS}")
    return problems


def github_anchor(heading):
    """The anchor GitHub gives a heading: lower case, punctuation dropped, spaces to hyphens."""
    text = heading.strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(markdown):
    return {github_anchor(line.lstrip("#")) for line in markdown.splitlines() if re.match(r"#{1,6} ", line)}


LINK = re.compile(r"\]\(([^)\s]+)\)|<img src=\"([^\"]+)\"")


def link_problems(path, text):
    """Relative links and pictures in a Markdown file that lead nowhere."""
    problems = []
    in_code = False
    for number, line in enumerate(text.splitlines(), 1):
        if line.startswith("```"):
            in_code = not in_code
        if in_code:
            continue
        for match in LINK.finditer(line):
            target = match.group(1) or match.group(2)
            if re.match(r"[a-z]+:", target):
                continue  # http:, https:, mailto:
            file_part, _, anchor = target.partition("#")
            resolved = os.path.normpath(os.path.join(os.path.dirname(path), file_part)) if file_part else path
            where = f"{os.path.relpath(path, ROOT)}:{number}: {target}"
            if not os.path.exists(resolved):
                problems.append(f"{where}: no such file")
            elif anchor and resolved.endswith(".md") and anchor not in anchors(read(resolved)):
                problems.append(f"{where}: no heading for #{anchor}")
    return problems


DOCUMENTS = docs_tables.documents(ROOT)


def test_the_readme_is_short_and_starts_with_the_two_commands():
    assert readme_problems(read(os.path.join(ROOT, "README.md"))) == []


def test_a_doctored_readme_fails_the_shape_check():
    readme = read(os.path.join(ROOT, "README.md"))
    assert readme_problems(readme.replace("scripts/test", "scripts/setup", 1))
    assert readme_problems(readme + "padding\n" * README_MAX_LINES)
    assert readme_problems("# armsim\n\nSome words first.\n\n```sh\nscripts/demo\nscripts/test\n```\n")


@pytest.mark.parametrize("path", DOCUMENTS, ids=lambda p: os.path.relpath(p, ROOT))
def test_every_copied_table_equals_its_source(path):
    _, stale = docs_tables.refresh(read(path), read_source)
    assert stale == [], f"run scripts/docs-tables: stale copies in {os.path.relpath(path, ROOT)}"


def test_the_headline_tables_are_copies():
    readme_blocks = docs_tables.marked_blocks(read(os.path.join(ROOT, "README.md")))
    assert any(spec.startswith("renders/table5.md") for spec in readme_blocks)
    assert any(spec.startswith("renders/league.md") for spec in readme_blocks)
    results_blocks = docs_tables.marked_blocks(read(os.path.join(ROOT, "docs", "results.md")))
    sources = {docs_tables.parse_spec(spec)[0] for spec in results_blocks}
    assert {"renders/table5.md", "renders/league.md", "models/training/paper/table1.csv"} <= sources


def test_a_doctored_copy_is_caught():
    text = read(os.path.join(ROOT, "docs", "results.md"))
    spec = docs_tables.marked_blocks(text)[0]
    start = text.index(f"<!-- from {spec} -->")
    end = text.index(docs_tables.END, start)
    block = text[start:end]
    doctored_block = re.sub(r"\| (\d)", lambda m: f"| {(int(m.group(1)) + 1) % 10}", block, count=1)
    assert doctored_block != block
    _, stale = docs_tables.refresh(text[:start] + doctored_block + text[end:], read_source)
    assert stale == [spec]


def doctored_cell(text, after):
    """`text` with the first decimal table cell after `after` changed in its last digit: a copy
    that must no longer match (whatever the regenerated numbers are)."""
    cell = re.compile(r"\| (\d+\.\d+) \|").search(text, text.index(after))
    digits = cell.group(1)
    changed = digits[:-1] + str((int(digits[-1]) + 1) % 10)
    return text[:cell.start(1)] + changed + text[cell.end(1):]


def test_a_doctored_source_is_caught():
    text = read(os.path.join(ROOT, "README.md"))
    league = doctored_cell(read_source("renders/league.md"), "Mean of squared errors after reaching the path")
    table5 = read_source("renders/table5.md")

    def doctored(path):
        return {"renders/league.md": league, "renders/table5.md": table5}[path]

    _, stale = docs_tables.refresh(text, doctored)
    assert stale == ["renders/league.md: Mean of squared errors after reaching the path"]


def test_a_marker_that_names_nothing_is_an_error():
    for spec in ["renders/table5.md: Scene `nowhere`",
                 "renders/table5.md: Scene `circle`; rows: No such row",
                 "renders/no_such_file.md: Scene `circle`",
                 "models/training/paper/table1.csv; columns: no_such_column",
                 "renders/table5.md: Scene `circle`; colour: blue"]:
        with pytest.raises(docs_tables.DocsTableError):
            docs_tables.refresh(f"<!-- from {spec} -->\n<!-- end -->\n", read_source)
    with pytest.raises(docs_tables.DocsTableError):
        docs_tables.refresh("<!-- from renders/table5.md: Scene `circle` -->\n| a |\n", read_source)


def test_the_script_refreshes_a_stale_copy_and_check_mode_reports_it(tmp_path):
    """The command on a copy of the tree: --check exits 1 on a stale copy, a plain run mends it."""
    shutil.copytree(os.path.join(ROOT, "docs"), tmp_path / "docs")
    shutil.copytree(os.path.join(ROOT, "renders"), tmp_path / "renders", ignore=shutil.ignore_patterns("*.png", "*.mp4"))
    for arm in os.listdir(os.path.join(ROOT, "models", "training")):
        source = os.path.join(ROOT, "models", "training", arm, "table1.csv")
        if os.path.exists(source):
            os.makedirs(tmp_path / "models" / "training" / arm)
            shutil.copy(source, tmp_path / "models" / "training" / arm)
    os.makedirs(tmp_path / "scripts")
    shutil.copy(SCRIPT, tmp_path / "scripts")
    readme = read(os.path.join(ROOT, "README.md"))
    (tmp_path / "README.md").write_text(doctored_cell(readme, "<!-- from renders/table5.md"), encoding="utf-8")
    script = [str(tmp_path / "scripts" / "docs-tables")]
    checked = subprocess.run(script + ["--check"], capture_output=True, text=True)
    assert checked.returncode == 1 and "README.md: stale table" in checked.stdout
    assert subprocess.run(script, capture_output=True).returncode == 0
    assert (tmp_path / "README.md").read_text(encoding="utf-8") == readme
    assert subprocess.run(script + ["--check"], capture_output=True).returncode == 0


@pytest.mark.parametrize("path", DOCUMENTS, ids=lambda p: os.path.relpath(p, ROOT))
def test_every_relative_link_leads_somewhere(path):
    assert link_problems(path, read(path)) == []


def test_a_broken_link_is_caught():
    path = os.path.join(ROOT, "README.md")
    assert link_problems(path, "[x](docs/no_such_page.md)\n")
    assert link_problems(path, "[x](docs/results.md#no-such-heading)\n")
    assert link_problems(path, "[x](docs/results.md#table-5-ours-beside-the-papers)\n") == []
