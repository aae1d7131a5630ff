"""Every YAML input (scenario, lift parameters, mechanism, sweep and tuning
specifications) is checked before Drake's loader reads it: a size and a
nesting limit, no duplicate keys, no aliases, one UTF-8 document; each
fault is one line naming the file, the line and the rule."""

import time

import pytest

from fault_helpers import one_line, run_cli, scenario_file
from lift_drake.io import MAX_YAML_BYTES, MAX_YAML_DEPTH

COMMANDS = {"run": ["run"], "statics": ["statics"], "sweep": ["sweep"],
            "tune": ["tune"]}


def test_a_large_file_is_refused_at_once(tmp_path):
    """A 50 MB scenario hung for more than 15 minutes (5 MB: 22 s, in
    silence); anything above 1 MiB is refused before it is read."""
    path = tmp_path / "big.yaml"
    with open(path, "w") as f:
        f.write("description: x\n")
        f.write("# " + "x" * 78 + "\n" * 1)
        for _ in range(5 * 2**20 // 80):
            f.write("# " + "x" * 77 + "\n")
    start = time.perf_counter()
    done = run_cli("run", path, "--out", tmp_path / "out")
    assert done.returncode == 2
    line = one_line(done)
    assert "is too large" in line and f"{MAX_YAML_BYTES:,} bytes" in line
    assert time.perf_counter() - start < 30


@pytest.mark.parametrize("text, match", [
    ("duration: 1.0\nduration: 2.0\n",
     "key 'duration' is given twice, on lines 1 and 2"),
    ("lift:\n  inertia:\n    load_mass: 1\n  physical: {gravity: 9}\n"
     "  inertia:\n    bar_mass: 2\n",
     "key 'lift.inertia' is given twice, on lines 2 and 5"),
    ("lift: {inertia: {load_mass: 1, load_mass: 2}}\n",
     "key 'lift.inertia.load_mass' is given twice"),
    ("a: &x [1, 2]\nb: *x\n", "anchors and aliases"),
    ("lift: " + "[" * (MAX_YAML_DEPTH + 5) + "]" * (MAX_YAML_DEPTH + 5)
     + "\n", f"nesting deeper than {MAX_YAML_DEPTH} levels"),
    ("duration: 1.0\n---\nduration: 2.0\n", "a second YAML document"),
    ("duration: [1.0\n", "line 2: not valid YAML"),
    ("- 1\n- 2\n", "test.yaml"),
    ("duration: 'unterminated\n", "not valid YAML"),
])
def test_malformed_yaml_is_one_line(tmp_path, text, match):
    path = scenario_file(tmp_path, text, "test.yaml")
    done = run_cli("run", path, "--out", tmp_path / "out")
    assert done.returncode == 2
    assert match in one_line(done)
    assert not (tmp_path / "out").exists()


def test_deep_nesting_does_not_crash_the_loader(tmp_path):
    """100,000 nested brackets in 200 kB: refused by the check, never given
    to the C++ loader (whose recursion it would overflow)."""
    path = scenario_file(tmp_path, "x: " + "[" * 100_000 + "]" * 100_000
                         + "\n")
    done = run_cli("run", path, "--out", tmp_path / "out")
    assert done.returncode == 2
    assert "nesting deeper than" in one_line(done)


def test_text_that_is_not_utf8_is_named_by_line(tmp_path):
    path = tmp_path / "latin.yaml"
    path.write_bytes(b"description: ok\ndescription2: caf\xe9\n")
    done = run_cli("run", path, "--out", tmp_path / "out")
    assert done.returncode == 2
    assert "line 2: byte 0xe9 is not UTF-8 text" in one_line(done)


@pytest.mark.parametrize("command", [
    ["sweep"], ["tune"], ["statics"],
])
def test_every_input_kind_is_checked(tmp_path, command):
    path = scenario_file(tmp_path, "name: x\nname: y\n", "input.yaml")
    done = run_cli(*command, path, "--out", tmp_path / "out")
    assert done.returncode == 2
    assert "key 'name' is given twice" in one_line(done)


def test_a_mechanism_file_is_checked_too(tmp_path):
    mechanism = scenario_file(tmp_path, "bodies: []\nbodies: []\n",
                              "mech.yaml")
    path = scenario_file(tmp_path, f"model: redundant\nmechanism: "
                         f"{mechanism.name}\n", "case.yaml")
    done = run_cli("run", path, "--out", tmp_path / "out")
    assert done.returncode == 2
    assert "key 'bodies' is given twice" in one_line(done)


def test_an_empty_file_is_the_defaults(tmp_path):
    path = scenario_file(tmp_path, "", "empty.yaml")
    done = run_cli("run", path, "--duration", "0.1", "--out",
                   tmp_path / "out")
    assert done.returncode == 0, done.stderr


@pytest.mark.parametrize("text, expected", [
    ("lift:\n  inertia: {load_mas: 800}\n",
     "lift.inertia.load_mas: unknown; did you mean load_mass?"),
    ("simulator: {acuracy: 1.0e-6}\n",
     "simulator.acuracy: unknown; did you mean accuracy?"),
    ("drive: {type: hydraulic, hydraulic: {cylinder: {bor: 0.1}}}\n",
     "drive.hydraulic.cylinder.bor: unknown; did you mean bore?"),
    ("faults: [{tipe: hose_burst}]\n",
     "faults[0].tipe: unknown; did you mean type?"),
    ("qqqq: 1\n", "qqqq: unknown (the keys of the file: name,"),
])
def test_an_unknown_key_names_its_section_and_the_nearest_known_one(
        tmp_path, text, expected):
    """Drake's loader says only "The fields ['load_mas'] were unknown to
    the schema": the error names the key's place and suggests the nearest
    known key of that section (none when nothing is close)."""
    done = run_cli("run", scenario_file(tmp_path, text), "--out",
                   tmp_path / "out")
    assert done.returncode == 2
    assert expected in one_line(done)
