"""The documentation's sources: what the Sphinx build (``.ci/run``) cannot
check by itself. The build checks every link, anchor, image and toctree
of the site with warnings as errors and executes both notebooks."""

import json
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"


def test_the_notebooks_are_stored_without_outputs():
    notebooks = sorted((DOCS / "tutorials").glob("*.ipynb"))
    assert [p.name for p in notebooks] == ["own_lift.ipynb",
                                          "paper_campaign.ipynb"]
    for path in notebooks:
        cells = json.loads(path.read_text())["cells"]
        code = [c for c in cells if c["cell_type"] == "code"]
        assert code, path
        for cell in code:
            assert cell["outputs"] == [], (path.name, cell["source"][:60])
            assert cell["execution_count"] is None, path.name


def test_the_api_reference_covers_every_module():
    api = (DOCS / "api.md").read_text()
    documented = set(re.findall(r"^\.\. automodule:: (\S+)$", api,
                                re.MULTILINE))
    modules = {".".join(p.relative_to(ROOT).with_suffix("").parts)
               .removesuffix(".__init__")
               for p in (ROOT / "lift_drake").rglob("*.py")}
    # The package's own __init__ holds only its docstring; __main__ runs
    # the command line (documented as lift_drake.cli).
    modules -= {"lift_drake", "lift_drake.__main__"}
    assert sorted(modules - documented) == []
    assert sorted(documented - modules) == []


def test_the_readme_links_resolve():
    readme = (ROOT / "README.md").read_text()
    links = re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", readme)
    local = [link for link in links if "://" not in link]
    assert local, "the README links into docs/"
    missing = [link for link in local if not (ROOT / link).exists()]
    assert missing == []
