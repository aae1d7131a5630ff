"""The campaign's report.html, parsed and rendered by a real browser
(headless Chromium). Skipped where Chromium is absent, never in CI."""

import base64
import html.parser
import os
import shutil
import subprocess

import pytest

from lift_drake.campaign import DRIVE_CASES

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu",
                  "--disable-quic", "--no-first-run",
                  "--disable-background-networking",
                  "--disable-component-update", "--disable-sync"]


class _Page(html.parser.HTMLParser):
    def __init__(self):
        super().__init__()
        self.tables, self.images, self.links, self.body = 0, [], [], {}

    def handle_starttag(self, tag, attrs):
        attrs = dict(attrs)
        if tag == "table":
            self.tables += 1
        elif tag == "img":
            self.images.append(attrs)
        elif tag == "a":
            self.links.append(attrs.get("href"))
        elif tag == "body":
            self.body = attrs


def parse(text: str) -> _Page:
    page = _Page()
    page.feed(text)
    return page


def test_report_is_self_contained(campaign):
    out, results, _ = campaign
    page = parse((out / "report.html").read_text())
    # Tables 8, 9, 10, the agreement and one per drive scenario.
    assert page.tables == 4 + len(DRIVE_CASES)
    figures = sum(len(list((out / folder).glob("*.png")))
                  for folder in ("figures", "drives", "stability"))
    diagrams = len(list(out.glob("diagram_*.png")))
    # Figures 4-11 and 13, one per drive scenario, B1's stability.
    assert figures == 9 + len(DRIVE_CASES) + 1
    # B1's stability section: its summary as `lift-drake stability` prints
    # it (the worst margin and where) above its figure.
    text = (out / "report.html").read_text()
    assert "Static stability of case B1 on its chassis" in text
    assert (out / "stability" / "B1.txt").read_text().splitlines()[0] \
        in text.replace("&#x27;", "'")
    assert "worst margin" in text
    assert len(page.images) == figures + diagrams
    for image in page.images:
        # Every picture is inline PNG data: no other file is needed.
        prefix = "data:image/png;base64,"
        assert image["src"].startswith(prefix)
        assert base64.b64decode(image["src"][len(prefix):])[:4] == \
            b"\x89PNG"
    # The B1 recording beside it, linked.
    assert page.links == ["b1_meshcat.html"]
    assert "meshcat" in (out / "b1_meshcat.html").read_text()[:5000].lower()


def _chromium(*args, timeout=120):
    if CHROMIUM is None:
        if os.environ.get("CI"):
            pytest.fail("Chromium is required in CI (.ci/run installs "
                        "Debian's chromium)")
        pytest.skip("headless Chromium not installed (Debian: apt-get "
                    "install chromium)")
    return subprocess.run([CHROMIUM, *CHROMIUM_FLAGS, *args],
                          capture_output=True, text=True, timeout=timeout)


def test_report_renders_in_chromium(campaign, tmp_path):
    out, _, _ = campaign
    # A copy with a probe that counts, once the page has loaded, the
    # tables in the DOM and the images the browser decoded.
    probe = tmp_path / "probe.html"
    probe.write_text((out / "report.html").read_text().replace(
        "</body>", "<script>window.addEventListener('load', () => {"
        "const images = Array.from(document.images);"
        "document.body.dataset.tables = "
        "document.querySelectorAll('table').length;"
        "document.body.dataset.images = images.length;"
        "document.body.dataset.loaded = images.filter("
        "i => i.complete && i.naturalWidth > 0).length;});</script></body>"))
    done = _chromium(f"--user-data-dir={tmp_path / 'profile'}",
                     "--virtual-time-budget=10000", "--dump-dom",
                     probe.as_uri())
    assert done.returncode == 0, done.stderr[-2000:]
    body = parse(done.stdout).body
    assert body.get("data-tables") == str(4 + len(DRIVE_CASES))
    assert int(body["data-images"]) >= 9 + len(DRIVE_CASES)
    assert body.get("data-loaded") == body["data-images"]

    screenshot = tmp_path / "report.png"
    done = _chromium(f"--user-data-dir={tmp_path / 'profile2'}",
                     "--window-size=1200,2400",
                     f"--screenshot={screenshot}",
                     (out / "report.html").as_uri())
    assert done.returncode == 0, done.stderr[-2000:]
    from matplotlib.image import imread

    pixels = imread(screenshot)[..., :3]
    # Not blank: tables and figures put dark ink on a good share of it.
    ink = (pixels.mean(axis=2) < 0.6).mean()
    assert ink > 0.01
    assert pixels.std() > 0.05
