"""report.html of `armsim compare --video`, opened in headless Chromium as a reader would: every
figure and the video load, the table has a row per metric, the console stays clean; and the same
checks catch a report whose image or video is broken."""
import os
import re

import pytest

import headless

pytestmark = headless.skip_unless_available()


@pytest.fixture(scope="module")
def comparison(tmp_path_factory, armsim_binary):
    import subprocess
    out = tmp_path_factory.mktemp("report") / "cmp"
    p = subprocess.run([armsim_binary, "compare", "rectangle", "--controllers", "nmpc,ctc", "--duration", "2",
                        "--video", "-q", "--out", str(out)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    assert f"Report: {out}/report.html" in p.stdout
    return out


def severe(log):
    return [entry for entry in log if entry.get("level") == "SEVERE"]


def test_every_figure_and_the_video_load_without_console_errors(comparison, tmp_path):
    report = comparison / "report.html"
    pngs = sorted(f for f in os.listdir(comparison / "figures") if f.endswith(".png"))
    metric_rows = sum(1 for line in (comparison / "comparison.md").read_text().splitlines()
                      if line.startswith("| ") and not line.startswith("| Performance factor"))
    assert len(pngs) >= 8 and metric_rows >= 10
    with headless.Browser(workdir=str(tmp_path)) as browser:
        browser.open(report)
        media = browser.media()
        assert media["title"] == "armsim compare: rectangle"
        assert len(media["images"]) == len(pngs)
        for image in media["images"]:
            assert image["width"] > 100 and image["height"] > 100, image
        assert len(media["videos"]) == 1
        video = media["videos"][0]
        assert video["error"] is None and video["ready"] >= 1, video
        assert (video["width"], video["height"]) == (1280, 720)
        assert abs(video["duration"] - 2.0) < 0.1, video
        assert media["table_rows"] == metric_rows
        assert severe(browser.console()) == []
        png = browser.screenshot(tmp_path / "report.png")
        assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10000
    # Self-contained: no image or video is fetched from a file (the links beside are extras).
    html = report.read_text()
    assert not re.search(r'<(img|video)[^>]* src="(?!data:)', html)


def test_the_checks_catch_a_broken_image_and_video(comparison, tmp_path):
    html = (comparison / "report.html").read_text()
    broken = html.replace('src="data:image/png;base64,', 'src="data:image/png;base64,AAAA', 1)
    broken = broken.replace('src="data:video/mp4;base64,', 'src="missing.mp4" data-was="', 1)
    broken = broken.replace("</body>", "<script>console.error('a script error');</script></body>")
    page = tmp_path / "broken.html"
    page.write_text(broken)
    with headless.Browser(workdir=str(tmp_path)) as browser:
        browser.open(page)
        media = browser.media()
        assert sum(1 for image in media["images"] if image["width"] == 0) == 1
        assert media["videos"][0]["error"] is not None
        messages = " ".join(entry["message"] for entry in severe(browser.console()))
        assert "a script error" in messages and "missing.mp4" in messages
