"""The experiments from Python and from the command are one library (src/experiment/): the same
files, byte for byte, on one machine, and the same outcome when a run does not complete."""
import json
import os

import pytest

import armsim

SOURCE = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
# Wall-clock figures differ between any two runs: timing.csv holds nothing else; JSON files lose
# these keys, tables and reports their rows, and every other byte must be equal.
TIMING_FILES = {"timing.csv"}
TIMING_KEYS = {"wall_time_s", "step_time_us", "real_time_factor", "compute_us"}
TIMING_ROWS = ("Compute per sample", "Real-time factor")


def tree(root):
    """{relative path: bytes} of every file under root (the staging manifest included)."""
    out = {}
    for d, _, files in os.walk(root):
        for f in files:
            path = os.path.join(d, f)
            with open(path, "rb") as fh:
                out[os.path.relpath(path, root)] = fh.read()
    return out


def without_timing(path, data):
    if path.endswith(".json"):
        def drop(v):
            if isinstance(v, dict):
                return {k: drop(x) for k, x in v.items() if k.split(".")[0] not in TIMING_KEYS}
            return [drop(x) for x in v] if isinstance(v, list) else v
        return drop(json.loads(data))
    # Rows naming a timing metric, and the sections (### headings) of one.
    kept, in_timing_section = [], False
    for line in data.decode().split("\n"):
        timing = any(r in line for r in TIMING_ROWS)
        if line.startswith("### "):
            in_timing_section = timing
        if not timing and not in_timing_section:
            kept.append(line)
    return kept


def same_outputs(a, b):
    """Both trees hold the same files, with the same bytes but for their wall-clock figures."""
    ta, tb = tree(a), tree(b)
    assert sorted(ta) == sorted(tb)
    differing = [p for p in ta if os.path.basename(p) not in TIMING_FILES and ta[p] != tb[p]
                 and without_timing(p, ta[p]) != without_timing(p, tb[p])]
    assert differing == []
    return ta


def test_compare_writes_the_commands_bytes(cli, tmp_path):
    code, out, err = cli(f"compare rectangle --controllers ctc,pid --duration 2 -q --no-figures --out {tmp_path}/cli")
    assert code == 0, err
    results = armsim.compare("rectangle", ["ctc", "pid"], duration=2, out=tmp_path / "py", figures=False)
    files = same_outputs(tmp_path / "cli", tmp_path / "py")
    assert {"comparison.md", "comparison.json", "ctc/timeseries.csv", "pid/timeseries.csv"} <= set(files)
    assert files["comparison.md"].decode() in out
    assert list(results) == ["ctc", "pid"]


def test_a_changed_run_is_told_apart(cli, tmp_path):
    # The check above can fail: a gain changed in one of the two gives other bytes.
    cli(f"compare rectangle --controllers ctc --duration 1 -q --no-figures --out {tmp_path}/cli")
    armsim.compare(armsim.load_scene("rectangle", **{"controllers.ctc.kp": 20}), ["ctc"], duration=1,
                   out=tmp_path / "py", figures=False)
    with pytest.raises(AssertionError):
        same_outputs(tmp_path / "cli", tmp_path / "py")


def test_league_writes_the_commands_bytes(cli, tmp_path):
    args = "rectangle circle --controllers ctc,pid --duration 1 -j 2 -q --no-figures"
    code, out, err = cli(f"league {args} --out {tmp_path}/cli")
    assert code == 0, err
    result = armsim.league(tmp_path / "py", ["rectangle", "circle"], ["ctc", "pid"], duration=1, jobs=2, figures=False)
    files = same_outputs(tmp_path / "cli", tmp_path / "py")
    assert {"league.md", "league.json", "rectangle/ctc/timeseries.csv", "circle/pid/timeseries.csv"} <= set(files)
    assert result["table"] == (tmp_path / "py" / "league.md").read_text()
    assert out.startswith("## League: 2 scenes x 2 controllers\n")  # the command prints the standings
    assert result["controllers"] == ["ctc", "pid"] and [s["name"] for s in result["scenes"]] == ["rectangle", "circle"]


def test_the_league_leaves_out_the_open_loop_baseline_by_default():
    assert "constant" in armsim.controllers()
    with pytest.raises(armsim.InputError, match="controllers: 'ctc' is named twice"):
        armsim.league("unused", ["rectangle"], ["ctc", "ctc"])
    assert not os.path.exists("unused")


def blowup_scene(directory):
    """A scene whose plant becomes unstable at 1.5 s (tests/test_runtime_unstable.cc's: a stiff
    elbow integrated only while a 100 kg payload adds inertia)."""
    with open(os.path.join(SOURCE, "models", "arm3.xml")) as f:
        arm = f.read()
    elbow = '<joint name="elbow" type="hinge"'
    (directory / "stiff_arm.xml").write_text(arm.replace(elbow, elbow + ' stiffness="2e5"', 1))
    with open(os.path.join(SOURCE, "models", "scenes", "rectangle.toml")) as f:
        scene = f.read()
    scene = scene.replace('model = "../arm3.xml"', 'model = "stiff_arm.xml"')
    weights = os.path.join(SOURCE, "models", "arm3.neural.json")
    scene = scene.replace("[controllers.nmpc]", f'[controllers.nmpc]\nweights = "{weights}"')
    scene += "\n[[events]]\ntime_s = 0.0\npayload_kg = 100.0\n[[events]]\ntime_s = 1.5\npayload_kg = 0.0\n"
    (directory / "blowup.toml").write_text(scene)
    return str(directory / "blowup.toml")


def test_an_incomplete_compare_has_one_outcome(cli, tmp_path):
    scene = blowup_scene(tmp_path)
    code, out, err = cli(f"compare {scene} --controllers ctc,pid --duration 3 -q --no-figures --out {tmp_path}/cli")
    assert code == 1 and out == ""
    with pytest.raises(armsim.IncompleteError) as info:
        armsim.compare(scene, ["ctc", "pid"], duration=3, out=tmp_path / "py", figures=False)
    # The same files: the partial run, no table, INCOMPLETE saying why and what was not run.
    files = same_outputs(tmp_path / "cli", tmp_path / "py")
    assert "comparison.md" not in files and "pid/timeseries.csv" not in files
    assert files["INCOMPLETE"].decode().endswith("pid: not run\n")
    # The same message, and the result so far carried by the exception.
    message = err.strip().split("\n")[-1]  # after the scene's warnings
    assert str(info.value) == message.replace(f"{tmp_path}/cli", str(tmp_path / "py"))[len("armsim: "):]
    results = info.value.result
    assert list(results) == ["ctc"] and not results["ctc"].complete
    assert "t = 1.50" in results["ctc"].incomplete_reason
    # Without an output directory nothing is written, and the outcome is the same exception.
    with pytest.raises(armsim.IncompleteError):
        armsim.compare(scene, ["ctc", "pid"], duration=3)


SMALL_SWEEP = os.path.join(SOURCE, "tests", "data", "sweep_small.toml")


def test_sweep_writes_the_commands_bytes(cli, tmp_path):
    code, out, err = cli(f"sweep {SMALL_SWEEP} -j 2 -q --no-figures --out {tmp_path}/cli")
    assert code == 0, err
    result = armsim.sweep(SMALL_SWEEP, tmp_path / "py", jobs=2, figures=False)
    files = same_outputs(tmp_path / "cli", tmp_path / "py")
    assert {"results.csv", "sweep.json", "report/report.md", "cases/000004/pid.json"} <= set(files)
    assert result["complete"] and result["cases"] == 5 and result["runs"] == 10
    assert files["report/report.md"].decode().startswith(result["merged"]["summary"])
    assert out.startswith("5 cases x 2 controllers: ")  # quiet: where the outputs are


def test_a_sharded_sweep_merged_from_python_is_the_commands_sweep(cli, tmp_path):
    code, _, err = cli(f"sweep {SMALL_SWEEP} -j 2 -q --no-figures --out {tmp_path}/cli")
    assert code == 0, err
    shards = [armsim.sweep(SMALL_SWEEP, tmp_path / "py", shard=f"{i}/2", jobs=2, figures=False) for i in range(2)]
    assert [s["merged"] for s in shards] == [None, None] and sum(s["cases"] for s in shards) == 5
    with pytest.raises(armsim.InputError, match="resume continues it"):
        armsim.sweep(SMALL_SWEEP, tmp_path / "py", shard="0/2", figures=False)
    assert armsim.sweep(SMALL_SWEEP, tmp_path / "py", shard="0/2", resume=True, figures=False)["done_before"] == 6
    merged = armsim.merge(tmp_path / "py", figures=False)
    assert merged["cases"] == 5 and merged["controllers"] == 2 and merged["complete"]
    same_outputs(tmp_path / "cli", tmp_path / "py")


def test_merge_of_a_partial_sweep_names_the_missing_runs(tmp_path):
    armsim.sweep(SMALL_SWEEP, tmp_path / "py", shard="1/2", figures=False)
    with pytest.raises(RuntimeError, match="runs have no result yet"):
        armsim.merge(tmp_path / "py", figures=False)
    with pytest.raises(armsim.InputError, match="not a sweep's output directory"):
        armsim.merge(tmp_path, figures=False)


def test_bench_from_python_measures_each_run_as_a_child_of_the_command(armsim_binary, tmp_path):
    result = armsim.bench(tmp_path / "py", ["rectangle"], ["ctc", "constant"], duration=0.5, jobs=2,
                          executable=armsim_binary)
    assert result["complete"] and not result["regressed"]
    assert [(r["scene"], r["controller"]) for r in result["runs"]] == [("rectangle", "ctc"), ("rectangle", "constant")]
    assert all(r["peak_rss_mib"] > 0 for r in result["runs"])
    assert (tmp_path / "py" / "bench.md").read_text() == result["table"]
    assert (tmp_path / "py" / "runs" / "rectangle" / "ctc" / "timeseries.csv").is_file()
    # Checked against itself: no regression, compare.md written.
    again = armsim.bench(tmp_path / "again", ["rectangle"], ["ctc"], duration=0.5, compare=tmp_path / "py" / "bench.json",
                         compute_threshold=1e6, executable=armsim_binary)
    assert not again["regressed"] and (tmp_path / "again" / "compare.md").read_text() == again["comparison"]
    with pytest.raises(armsim.InputError, match="compare"):
        armsim.bench(tmp_path / "bad", ["rectangle"], ["ctc"], compare=tmp_path / "none.json", executable=armsim_binary)
    assert not os.path.exists(tmp_path / "bad")


def test_render_runs_replays_what_the_command_replays(cli, tmp_path):
    code, _, err = cli(f"compare rectangle --controllers ctc,pid --duration 0.2 -q --no-figures --out {tmp_path}/runs")
    assert code == 0, err
    runs = f"{tmp_path}/runs/ctc {tmp_path}/runs/pid"
    code, _, err = cli(f"render {runs} --width 320 --height 240 -q --out {tmp_path}/cli.mp4")
    assert code == 0, err
    video = armsim.render_runs([tmp_path / "runs" / "ctc", tmp_path / "runs" / "pid"], out=tmp_path / "py.mp4",
                               width=320, height=240)
    assert video["frames"] == 5
    assert (tmp_path / "cli.mp4").read_bytes() == (tmp_path / "py.mp4").read_bytes()
    with pytest.raises(armsim.InputError, match="not a run directory"):
        armsim.render_runs([tmp_path], out=tmp_path / "bad.mp4")


def test_slurm_jobs_are_the_commands_scripts(cli, armsim_binary, tmp_path):
    code, out, err = cli(f"sweep {SMALL_SWEEP} --slurm --shards 2 -j 3 --partition short --time 0:10:00 -q "
                         f"--out {tmp_path}/cli")
    assert code == 0, err
    jobs = armsim.slurm_jobs(SMALL_SWEEP, tmp_path / "py", shards=2, jobs=3, partition="short", time="0:10:00",
                             executable=os.path.realpath(armsim_binary))
    assert jobs["shards"] == 2 and jobs["out"] == str(tmp_path / "py")
    cli_files, py_files = tree(tmp_path / "cli"), tree(tmp_path / "py")
    assert sorted(cli_files) == sorted(py_files) == ["slurm/merge.sbatch", "slurm/sweep.sbatch", "sweep.json", "sweep.toml"]
    # The same scripts but for the directory they write to.
    for name in cli_files:
        assert cli_files[name].replace(str(tmp_path / "cli").encode(), b"OUT") == \
            py_files[name].replace(str(tmp_path / "py").encode(), b"OUT"), name
    assert f"{tmp_path}/cli/slurm/sweep.sbatch (2 array tasks)" in out


def test_an_incomplete_league_has_one_outcome(cli, tmp_path):
    scene = blowup_scene(tmp_path)
    code, out, err = cli(f"league {scene} --controllers ctc,pid --duration 3 -q --no-figures --out {tmp_path}/cli")
    assert code == 1
    with pytest.raises(armsim.IncompleteError) as info:
        armsim.league(tmp_path / "py", [scene], ["ctc", "pid"], duration=3, figures=False)
    files = same_outputs(tmp_path / "cli", tmp_path / "py")
    assert {"league.md", "rectangle/ctc/INCOMPLETE"} <= set(files)  # the scene is named rectangle still
    message = err.strip().split("\n")[-1]
    assert str(info.value) == message.replace(f"{tmp_path}/cli", str(tmp_path / "py"))[len("armsim: "):]
    assert info.value.result["table"] == (tmp_path / "py" / "league.md").read_text()


def test_an_incomplete_sweep_has_one_outcome(cli, tmp_path):
    spec = tmp_path / "blowup_sweep.toml"
    spec.write_text(f'name = "blowup"\nscene = "{blowup_scene(tmp_path)}"\ncontrollers = ["ctc"]\nduration_s = 3.0\n'
                    '[[vary]]\nkey = "path.speed_mps"\nvalues = [0.01, 0.02]\n')
    code, _, err = cli(f"sweep {spec} -q --no-figures --out {tmp_path}/cli")
    assert code == 1
    with pytest.raises(armsim.IncompleteError) as info:
        armsim.sweep(spec, tmp_path / "py", figures=False)
    files = same_outputs(tmp_path / "cli", tmp_path / "py")
    assert b"false" in files["results.csv"]
    message = err.strip().split("\n")[-1]
    assert str(info.value) == message.replace(f"{tmp_path}/cli", str(tmp_path / "py"))[len("armsim: "):]
    assert info.value.result["merged"]["incomplete"] == 2
    with pytest.raises(armsim.IncompleteError):  # merging again: the same outcome
        armsim.merge(tmp_path / "py", figures=False)


def test_jobs_out_of_range_are_refused_before_anything_is_written(tmp_path):
    with pytest.raises(armsim.InputError, match="^jobs: -1 is not in"):
        armsim.league(tmp_path / "league", ["rectangle"], ["ctc"], jobs=-1)
    with pytest.raises(armsim.InputError, match="^jobs: 2000 is not in"):
        armsim.sweep(SMALL_SWEEP, tmp_path / "sweep", jobs=2000, figures=False)
    assert os.listdir(tmp_path) == []
