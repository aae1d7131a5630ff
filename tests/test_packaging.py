"""What a wheel or a plain ``pip install .`` ships: every package of the
source tree (pyproject.toml lists them by name, so a new one must be
added there; the drives were not, and only the installed smoke test of
.ci/run saw it)."""

import tomllib

from conftest import PROJECT_ROOT


def test_every_package_of_the_source_tree_is_listed_for_the_install():
    listed = set(tomllib.loads((PROJECT_ROOT / "pyproject.toml").read_text())
                 ["tool"]["setuptools"]["packages"])
    found = {".".join(path.parent.relative_to(PROJECT_ROOT).parts)
             for path in (PROJECT_ROOT / "lift_drake").rglob("__init__.py")}
    assert found <= listed, f"not in pyproject.toml: {sorted(found - listed)}"
