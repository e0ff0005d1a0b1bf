"""The Python session of docs/python.md runs as printed."""
import os
import re

PYTHON_DOC = os.path.join(os.path.dirname(__file__), "..", "..", "docs", "python.md")


def test_the_python_doc_session_runs(capsys):
    text = open(PYTHON_DOC, encoding="utf-8").read()
    section = text[text.index("## A session"):]
    code = re.search(r"```python\n(.*?)```", section, re.S).group(1)
    namespace = {}
    exec(compile(code, "docs/python.md", "exec"), namespace)
    runs = namespace["runs"]
    assert list(runs) == ["PD", "ctc", "nmpc"]
    assert runs["PD"].summary["transition_time_s"] is not None  # the session's PD reaches the circle
    assert "| PD | ctc | nmpc |" in capsys.readouterr().out
