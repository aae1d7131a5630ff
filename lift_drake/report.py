"""The campaign's report: one self-contained HTML page a person opens.

``write_report(results, folder)`` writes ``report.html`` beside the
campaign's other outputs: Tables 8-10 and the agreement tests (from
``campaign.tables_markdown``), a section per drive scenario (its table
and ``drives/<case>.png``), the static stability of the campaign's
stability case (``stability/<case>.txt`` and ``.png``), every figure and
block diagram embedded as
PNG data, the machine and the versions, and a link to the B1 meshcat
recording (``b1_meshcat.html``, a page of its own: Meshcat's recording
carries its own viewer, several MB, so it is not inlined). The page needs
no network and no other file except that recording.
"""

import base64
import html
import importlib.metadata
from pathlib import Path

from lift_drake.io import write_text_atomic

STYLE = """
body { font-family: system-ui, sans-serif; margin: 2em auto; max-width: 1100px;
       color: #222; line-height: 1.4; }
h1 { font-size: 1.6em; } h2 { border-bottom: 1px solid #ccc; margin-top: 2em; }
table { border-collapse: collapse; margin: 0.5em 0 1.5em; font-size: 0.9em; }
th, td { border: 1px solid #bbb; padding: 0.25em 0.6em; text-align: right; }
th { background: #f0f0f0; } td:first-child, th:first-child { text-align: left; }
figure { margin: 1em 0 2em; } figure img { max-width: 100%; border: 1px solid #ddd; }
figcaption { font-size: 0.9em; color: #555; }
.note { color: #555; font-size: 0.9em; }
"""


def markdown_tables_html(markdown: str) -> str:
    """The campaign's Markdown (bold titles, pipe tables, plain lines) as
    HTML; every text is escaped."""
    out, rows = [], []

    def flush():
        if not rows:
            return
        header, body = rows[0], [r for r in rows[2:]]
        out.append("<table><thead><tr>" + "".join(
            f"<th>{html.escape(c)}</th>" for c in header) + "</tr></thead>"
            "<tbody>" + "".join("<tr>" + "".join(
                f"<td>{html.escape(c)}</td>" for c in row) + "</tr>"
                for row in body) + "</tbody></table>")
        rows.clear()

    for line in markdown.splitlines():
        line = line.strip()
        if line.startswith("|"):
            rows.append([c.strip() for c in line.strip("|").split("|")])
            continue
        flush()
        if line.startswith("**") and line.endswith("**"):
            out.append(f"<h3>{html.escape(line.strip('*'))}</h3>")
        elif line:
            out.append(f"<p>{html.escape(line)}</p>")
    flush()
    return "\n".join(out)


def _section(markdown: str, title: str) -> str:
    """The lines of ``markdown`` from the bold title starting with
    ``title`` up to the next bold title."""
    lines, inside = [], False
    for line in markdown.splitlines():
        if line.startswith("**"):
            inside = line.startswith(f"**{title}")
        if inside:
            lines.append(line)
    return "\n".join(lines)


def _image(path: Path, caption: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return (f'<figure><img alt="{html.escape(caption)}" '
            f'src="data:image/png;base64,{data}">'
            f"<figcaption>{html.escape(caption)}</figcaption></figure>")


def _versions() -> dict:
    versions = {}
    for package in ("lift_drake", "drake", "numpy", "matplotlib"):
        try:
            versions[package] = importlib.metadata.version(package)
        except importlib.metadata.PackageNotFoundError:
            versions[package] = "not installed"
    return versions


FIGURE_CAPTIONS = {
    "fig04_bar": "Figure 4: cases A1-A3, minimal model: bar angle and rate",
    "fig05_platform": "Figure 5: cases A1-A3: platform height and speed",
    "fig06_roller": "Figure 6: cases A1-A3: roller position and speed",
    "fig07_forces": "Figure 7: cases A1-A3: feedforward, feedback and "
                    "total force",
    "fig08_bar": "Figure 8: cases B1-B3: bar angle and rate",
    "fig09_platform": "Figure 9: cases B1-B3: platform height and speed",
    "fig10_roller": "Figure 10: cases B1-B3: roller position and speed",
    "fig11_forces": "Figure 11: cases B1-B3: feedforward, feedback and "
                    "total force",
    "fig13_agreement": "Figure 13: Section 6.4's static and dynamic "
                       "agreement tests on every model, and each model's "
                       "difference from the minimal model in the dynamic "
                       "test",
}


def write_report(folder: Path, tables_markdown: str, machine: dict,
                 wall_time: float, recording: str | None,
                 campaign_id: str = "") -> Path:
    """Writes ``folder/report.html`` from the campaign outputs already in
    ``folder`` (figures/, diagram_*.png) and returns its path.
    ``recording``: the file name of the B1 meshcat recording beside it, or
    None if none was written."""
    folder = Path(folder)
    parts = ["<h1>lift_drake: the paper's campaign (Section 6)</h1>",
             f'<p class="note">Written by <code>lift-drake campaign</code> in '
             f"{wall_time:.1f} s on {html.escape(str(machine.get('cpu')))}, "
             f"{machine.get('cores')} cores, Python "
             f"{html.escape(str(machine.get('python')))}, "
             + ", ".join(f"{html.escape(k)} {html.escape(v)}"
                         for k, v in _versions().items())
             + f", {html.escape(str(machine.get('date')))}. Campaign "
             f'<span id="campaign-id">{html.escape(campaign_id)}</span>.</p>',
             "<h2>Tables 8-10 and the agreement tests</h2>",
             markdown_tables_html(tables_markdown.split(
                 "\n**Drive scenario")[0]),
             "<h2>Figures</h2>"]
    for path in sorted((folder / "figures").glob("*.png")):
        parts.append(_image(path, FIGURE_CAPTIONS.get(path.stem, path.stem)))
    for path in sorted((folder / "drives").glob("*.png")):
        parts += [f"<h2>Drive scenario {html.escape(path.stem)}</h2>",
                  markdown_tables_html(_section(tables_markdown,
                                                f"Drive scenario {path.stem}:")),
                  _image(path, f"{path.stem} on every model: height, force "
                         "on the lift and the drive's signal")]
    for path in sorted((folder / "stability").glob("*.png")):
        text = path.with_suffix(".txt").read_text()
        parts += [f"<h2>Static stability of case {html.escape(path.stem)} "
                  "on its chassis</h2>",
                  '<p class="note">Wheel reactions and tipping margins over '
                  "its heights, load placements and wind directions "
                  "(<code>lift-drake stability</code>); the chassis, wind, "
                  "manual force and overload factor are illustrative unless "
                  "the scenario sets the values of the standard that "
                  "applies (EN 280-1 / ISO 16368, ANSI A92.20, CSA "
                  "B354.6).</p>",
                  f"<pre>{html.escape(text)}</pre>",
                  _image(path, f"Case {path.stem}: the support polygon with "
                         "the weights' resultant from h_0 to h_e, and the "
                         "allowed load over the height")]
    parts.append("<h2>Block diagrams (Figure 12)</h2>")
    diagrams = sorted(folder.glob("diagram_*.png"))
    if diagrams:
        parts += [_image(p, f"The closed loop on the {p.stem[8:]} model")
                  for p in diagrams]
    else:
        parts.append('<p class="note">Graphviz was not installed: the '
                     "diagrams are written as their .dot sources only "
                     "(diagram_*.dot).</p>")
    parts.append("<h2>Case B1 in 3D</h2>")
    if recording:
        parts.append(f'<p><a href="{html.escape(recording)}">Open the meshcat '
                     "recording of case B1</a> (the plant's geometry, 30 "
                     "frames per simulated second; press play in its "
                     "Animations panel).</p>")
    else:
        parts.append('<p class="note">No recording was written.</p>')
    page = ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<title>lift_drake campaign</title><style>" + STYLE
            + "</style></head><body>\n" + "\n".join(parts)
            + "\n</body></html>\n")
    return write_text_atomic(folder / "report.html", page)
