"""Python and the command over the same core: the same bytes, the same messages."""
import json
import os

import pytest

import armsim

# Wall-clock figures: they differ between any two runs.
TIMING_KEYS = {"wall_time_s", "step_time_us", "real_time_factor"}


def read(path):
    with open(path, "rb") as f:
        return f.read()


def test_run_gives_the_commands_series_and_summary(cli, tmp_path):
    code, _, err = cli(f"run rectangle -c ctc --duration 4 -q --out {tmp_path}/cli")
    assert code == 0, err
    result = armsim.run("rectangle", controller="ctc", duration=4)
    result.save(tmp_path / "py")
    for name in ("timeseries.csv",):
        assert read(tmp_path / "cli" / name) == read(tmp_path / "py" / name)
    a = json.loads(read(tmp_path / "cli" / "summary.json"))
    b = json.loads(read(tmp_path / "py" / "summary.json"))
    assert a.keys() == b.keys()
    assert {k: v for k, v in a.items() if k not in TIMING_KEYS} == {k: v for k, v in b.items() if k not in TIMING_KEYS}
    # result.summary is summary.json's dict; result.series its columns.
    assert {k for k in result.summary} == set(a)
    assert list(result.series) == read(tmp_path / "cli" / "timeseries.csv").decode().splitlines()[0].split(",")


def test_overrides_are_the_commands_set(cli, tmp_path):
    code, _, err = cli(f"run circle -c pid --duration 2 -q --set controllers.pid.kp=1500 "
                       f"--set 'plant.ra_scale=[1.2, 1.0, 1.0]' --out {tmp_path}/cli")
    assert code == 0, err
    scene = armsim.load_scene("circle", **{"controllers.pid.kp": 1500, "plant.ra_scale": [1.2, 1.0, 1.0]})
    assert scene.overrides == ["controllers.pid.kp=1500", "plant.ra_scale=[1.2, 1.0, 1.0]"]
    armsim.run(scene, "pid", duration=2).save(tmp_path / "py")
    assert read(tmp_path / "cli" / "timeseries.csv") == read(tmp_path / "py" / "timeseries.csv")
    summary = json.loads(read(tmp_path / "py" / "summary.json"))
    assert summary["overrides"] == scene.overrides


def test_compare_writes_the_commands_runs(cli, tmp_path):
    code, _, err = cli(f"compare rectangle --controllers ctc,pid --duration 2 -q --no-figures --out {tmp_path}/cli")
    assert code == 0, err
    results = armsim.compare("rectangle", ["ctc", "pid"], duration=2, out=tmp_path / "py", figures=False)
    assert list(results) == ["ctc", "pid"]
    for c in results:
        assert read(tmp_path / "cli" / c / "timeseries.csv") == read(tmp_path / "py" / c / "timeseries.csv")
    assert os.path.exists(tmp_path / "py" / "comparison.md")
    assert "| ctc | pid |" in armsim.comparison_table("rectangle", list(results.values()))


# Each bad input: the Python call and the command line that must fail with the same message.
BAD = [
    (lambda: armsim.load_scene("no_such_scene"), "check no_such_scene"),
    (lambda: armsim.load_scene("rectangle", **{"controllers.ctc.kpp": 1}), "check rectangle --set controllers.ctc.kpp=1"),
    (lambda: armsim.load_scene("rectangle", **{"controllers.ctc.kp": -1}), "check rectangle --set controllers.ctc.kp=-1"),
    (lambda: armsim.load_scene("rectangle", **{"duration_s": "long"}), "check rectangle --set 'duration_s=\"long\"'"),
    (lambda: armsim.load_scene("rectangle", **{"path.speed_m_s": float("nan")}), "check rectangle --set path.speed_m_s=nan"),
    (lambda: armsim.load_scene("rectangle", **{"nokey": 1}), "check rectangle --set nokey=1"),
    (lambda: armsim.run("rectangle", "nosuch"), "run rectangle -c nosuch --out {tmp}/x"),
    (lambda: armsim.run("rectangle", "ctc", duration=-1), "run rectangle -c ctc --duration -1 --out {tmp}/x"),
    (lambda: armsim.run("rectangle", "nmpc@nosuch"), "run rectangle -c nmpc@nosuch --out {tmp}/x"),
]


@pytest.mark.parametrize("call,args", BAD)
def test_bad_input_raises_the_commands_message(cli, tmp_path, call, args):
    code, _, err = cli(args.format(tmp=tmp_path))
    assert code == 2
    assert err.startswith("armsim: error: ")
    with pytest.raises(armsim.InputError) as info:
        call()
    assert isinstance(info.value, ValueError)
    message = err[len("armsim: error: "):].rstrip("\n")
    assert str(info.value) == message.replace("--duration", "duration")
    assert not os.path.exists(tmp_path / "x")


def test_bad_values_of_python_types_are_refused_before_armsim():
    with pytest.raises(TypeError, match="override 'duration_s'"):
        armsim.load_scene("rectangle", duration_s=object())


def test_plugin_controllers_load_into_python(example_plugin):
    armsim.load_plugin(example_plugin)
    assert "gravity-pd" in armsim.controllers()
    entry = [e for e in armsim.controllers(details=True) if e["name"] == "gravity-pd"][0]
    assert entry["plugin"] == os.path.realpath(example_plugin)
    result = armsim.run("rectangle", "gravity-pd", duration=3)
    assert result.complete and result.summary["transition_time_s"] < 3
    assert "diag_saturated" in result.series


def test_train_writes_the_commands_files(cli, tmp_path):
    code, out, err = cli(f"train circle --epochs 3 --seed 3 -q --out {tmp_path}/cli/w.json --csv-dir {tmp_path}/cli")
    assert code == 0, err
    table = armsim.train("circle", out=tmp_path / "py" / "w.json", epochs=3, seed=3, csv_dir=tmp_path / "py")
    for name in ("w.json", "table1.json", "table1.csv", "training_trajectory.csv", "test_predictions.csv", "mu_history.csv"):
        assert read(tmp_path / "cli" / name) == read(tmp_path / "py" / name), name
    assert table["weights_file"] == str(tmp_path / "py" / "w.json")
    assert table["table_text"] in out
    with pytest.raises(armsim.InputError, match="epochs: must be >= 1"):
        armsim.train("circle", out=tmp_path / "bad" / "w.json", epochs=0)
    assert not os.path.exists(tmp_path / "bad")


def test_render_makes_the_commands_video(cli, tmp_path):
    args = "--duration 0.2 --width 320 --height 240 -q"
    code, _, err = cli(f"render rectangle --controllers ctc,pid {args} --out {tmp_path}/cli.mp4")
    assert code == 0, err
    video = armsim.render("rectangle", ["ctc", "pid"], out=tmp_path / "py.mp4", duration=0.2, width=320, height=240)
    assert video["frames"] == 5 and video["path"] == str(tmp_path / "py.mp4")
    assert os.path.getsize(tmp_path / "py.mp4") > 0
    assert read(tmp_path / "cli.mp4") == read(tmp_path / "py.mp4")
    # Results replayed: no simulation, the same video.
    scene = armsim.load_scene("rectangle")
    runs = armsim.compare(scene, ["ctc", "pid"], duration=0.2)
    armsim.render(scene, list(runs.values()), out=tmp_path / "replay.mp4", width=320, height=240)
    assert read(tmp_path / "replay.mp4") == read(tmp_path / "py.mp4")
    with pytest.raises(armsim.InputError, match="layout"):
        armsim.render("rectangle", ["ctc"], out=tmp_path / "bad.mp4", layout="diagonal")
    assert not os.path.exists(tmp_path / "bad.mp4")


def test_the_summary_carries_the_speed_verdict(tmp_path):
    # rectangle states 35 deg/s; pid on the direct reference reaches the path far faster (the
    # verdict's rule: 1.05 x limit), on the limited approach it keeps the limit.
    direct = armsim.load_scene("rectangle", **{"controllers.pid.approach": "direct"})
    pid = armsim.run(direct, controller="pid", duration=2).summary
    assert pid["max_speed_ratio"] == pytest.approx(pid["max_any_joint_speed_deg_s"] / 35.0)
    assert pid["max_speed_ratio"] > 1.05
    assert pid["compliance_verdict"] == "non-compliant" and pid["speed_limit_compliant"] == 0
    assert pid["speed_excess_integral_deg"] > 0
    limited = armsim.run("rectangle", controller="pid", duration=2).summary
    assert limited["compliance_verdict"] == "compliant" and limited["max_speed_ratio"] <= 1.05
    # A scene that states no limit: no verdict, no ratio.
    text = open(os.path.join(os.path.dirname(__file__), "..", "..", "models", "scenes", "rectangle.toml")).read()
    models = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", "..", "models"))
    text = "\n".join(l for l in text.splitlines() if not l.startswith("joint_speed_limit_deg_s"))
    text = text.replace('"../', '"' + models + "/")
    (tmp_path / "no_limit.toml").write_text(text)
    free = armsim.run(str(tmp_path / "no_limit.toml"), controller="ctc", duration=1).summary
    assert free["compliance_verdict"] == "no limit"
    assert free["speed_limit_compliant"] is None and free["max_speed_ratio"] is None
