"""The README's Python session runs as printed."""
import os
import re

README = os.path.join(os.path.dirname(__file__), "..", "..", "README.md")


def test_the_readme_python_session_runs(capsys):
    text = open(README, encoding="utf-8").read()
    section = text[text.index("### From Python"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    namespace = {}
    exec(compile(code, "README.md", "exec"), namespace)
    runs = namespace["runs"]
    assert list(runs) == ["PD", "ctc", "nmpc"]
    assert runs["PD"].summary["transition_time_s"] is not None  # the README's PD reaches the circle
    assert "| PD | ctc | nmpc |" in capsys.readouterr().out
