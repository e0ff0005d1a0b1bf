"""The Python examples (examples/python/) run as a user runs them: each a process of this
interpreter, in an empty working directory, with this environment (PYTHONPATH: build/python)."""
import os
import re
import subprocess
import sys

import pytest

EXAMPLES = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "examples", "python")
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def run_example(name, cwd, *args):
    env = dict(os.environ)  # PYTHONPATH made absolute: the example runs in another directory
    env["PYTHONPATH"] = os.pathsep.join(os.path.abspath(p) for p in env.get("PYTHONPATH", "").split(os.pathsep) if p)
    p = subprocess.run([sys.executable, os.path.join(EXAMPLES, name), *args], cwd=cwd, env=env,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, f"{name} exited {p.returncode}:\n{p.stdout}\n{p.stderr}"
    return p.stdout


@pytest.mark.parametrize("args,png", [((), "pd_circle.png"), (("plot.png",), "plot.png")])
def test_pd_circle_prints_the_table_and_plots(tmp_path, args, png):
    out = run_example("pd_circle.py", tmp_path, *args)
    header = next(line for line in out.splitlines() if line.startswith("|"))
    assert [c.strip() for c in header.strip("|").split("|")][1:4] == ["py-pd", "ctc", "pid"], header
    reach = next(line for line in out.splitlines() if line.startswith("| Transition time"))
    assert 0 < float(reach.split("|")[2]) < 5, reach  # the PD reaches the circle
    assert f"wrote {png}" in out
    with open(tmp_path / png, "rb") as f:
        assert f.read(8) == PNG_MAGIC
    assert os.listdir(tmp_path) == [png]


def test_parameter_study_prints_a_row_per_gain(tmp_path):
    out = run_example("parameter_study.py", tmp_path)
    rows = {}
    for line in out.splitlines()[1:]:
        kp, mse, reach = re.fullmatch(r"\s*(\d+)\s+(\S+)\s+(.+?)\s*", line).groups()
        rows[int(kp)] = (mse, reach)
    assert sorted(rows) == [4, 8, 12, 24, 48]
    for kp, (mse, reach) in rows.items():  # every gain reaches the rectangle within the 10 s
        assert float(mse) >= 0 and 0 < float(reach) < 10, (kp, mse, reach)
    assert os.listdir(tmp_path) == []
