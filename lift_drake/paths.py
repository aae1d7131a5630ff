"""Where the project's data lives, in any kind of install.

The SDF, the scenarios and the mechanism files are package data
(``lift_drake.data.*``, mapped from the top-level folders by
``pyproject.toml``): ``data_folder`` finds each folder through the import
system, so a wheel reads its own copy and an editable install the source
tree, from any working folder. ``add_package_map`` makes the SDF
reachable as ``package://lift_drake/scissor_lift.sdf`` for Drake's parser
(the folder carries the ``package.xml`` of the ROS package ``lift_drake``).
"""

import importlib.util
from pathlib import Path


def data_folder(kind: str) -> Path:
    """The installed folder of ``kind`` (``sdf``, ``scenarios`` or
    ``mechanisms``): the data package of a wheel or non-editable install,
    else the folder of the source tree beside the package (an editable
    install or a checkout: setuptools' editable finder does not resolve
    data packages that carry no ``__init__.py``)."""
    try:
        spec = importlib.util.find_spec(f"lift_drake.data.{kind}")
    except ModuleNotFoundError:
        spec = None
    if spec is not None and spec.submodule_search_locations:
        return Path(list(spec.submodule_search_locations)[0])
    source = Path(__file__).resolve().parent.parent / kind
    if source.is_dir():
        return source
    raise FileNotFoundError(
        f"lift_drake's data folder {kind!r} is not installed: reinstall the "
        "package (pip install .)")


SDF_DIR = data_folder("sdf")
SCENARIO_DIR = data_folder("scenarios")
MECHANISM_DIR = data_folder("mechanisms")

LIFT_SDF = SDF_DIR / "scissor_lift.sdf"
"""The SDF of the paper's lift (``lift_sdf_text(LiftParameters())``)."""
LIFT_SDF_URL = "package://lift_drake/scissor_lift.sdf"
"""The same SDF for Drake's parser, once ``add_package_map`` is called."""
PAPER_LIFT_YAML = SCENARIO_DIR / "lift_paper.yaml"
"""The paper's parameters, Tables 1-3, as YAML."""
PAPER_MECHANISM_YAML = MECHANISM_DIR / "paper_lift.yaml"
"""The paper's lift as Mechanism data (Tables 4-6) for the redundant model."""


def add_package_map(package_map) -> None:
    """Registers the ROS package ``lift_drake`` (the SDF folder) with a
    ``pydrake.multibody.parsing.PackageMap``, e.g. ``parser.package_map()``."""
    if not package_map.Contains("lift_drake"):
        package_map.AddPackageXml(str(SDF_DIR / "package.xml"))
