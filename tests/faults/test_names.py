"""Names go into file names: a scenario's, a sweep's or a tuning
specification's ``name:`` is validated when loaded, so no output escapes
its folder (``../../../evil``, ``/tmp/x``) and no control or
bidirectional character gets into a file name."""

import os

import pytest

from fault_helpers import one_line, run_cli, scenario_file
from lift_drake.errors import UserError
from lift_drake.outputs import Staging, check_name, name_from_stem

BAD_NAMES = ["../../../evil", "/tmp/x", "a/b", "line\nbreak",
             "right\u202eleft", "", ".hidden", "-dash", "x" * 65, "a b",
             "caf\u00e9"]


@pytest.mark.parametrize("name", BAD_NAMES)
def test_bad_names_are_refused(name):
    with pytest.raises(UserError, match="name = .* is invalid: must be 1 "
                       "to 64 characters"):
        check_name("name", name)


@pytest.mark.parametrize("name", ["B1", "my_lift-2.0", "case+1", "x" * 64])
def test_good_names_pass(name):
    check_name("name", name)


def test_a_scenario_named_to_escape_writes_nothing_anywhere(tmp_path):
    """``name: ../../../evil`` in a scenario wrote its CSV three folders
    up, exit 0; now a one-line error naming the field and the form."""
    work = tmp_path / "a" / "b" / "c"
    work.mkdir(parents=True)
    path = scenario_file(work, "name: ../../../evil\nduration: 0.1\n")
    done = run_cli("run", path, "--out", work / "out")
    assert done.returncode == 2
    line = one_line(done)
    assert "name = '../../../evil' is invalid" in line
    assert "letters, digits" in line
    assert not any(p.name.startswith("evil") for p in tmp_path.rglob("*"))
    assert not (work / "out").exists()


@pytest.mark.parametrize("kind, text", [
    ("sweep", "name: /tmp/x\nbase: A1\nfields:\n  - path: "
     "lift.inertia.load_mass\n    values: [100]\n"),
    ("tune", "name: \"bad\\nname\"\nbase: A1\n"),
])
def test_sweep_and_tuning_names_are_checked(tmp_path, kind, text):
    path = scenario_file(tmp_path, text, "spec.yaml")
    done = run_cli(kind, path, "--out", tmp_path / "out")
    assert done.returncode == 2
    assert "is invalid: must be 1 to 64 characters" in one_line(done)
    assert not (tmp_path / "out").exists()
    assert not os.path.exists("/tmp/x_tuned.yaml")


def test_a_name_from_a_file_stem_is_made_valid(tmp_path):
    """A file without ``name:`` is named after its stem, made valid:
    a file called 'my lift (v2).yaml' runs as my_lift__v2_."""
    assert name_from_stem("my lift (v2)") == "my_lift__v2_"
    assert name_from_stem("..") == "custom"
    path = scenario_file(tmp_path, "duration: 0.1\n", "my lift (v2).yaml")
    done = run_cli("run", path, "--out", tmp_path / "out")
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "out" / "my_lift__v2__minimal.csv").is_file()


def test_output_paths_are_checked_to_lie_inside_their_folder(tmp_path):
    staging = Staging(tmp_path / "staging", tmp_path / "out")
    for relative in ("../x.csv", "/etc/x", "a/../../x", "", ".lift_drake/x"):
        with pytest.raises(UserError, match="not a path inside"):
            staging.file(relative)


def test_a_shipped_name_cannot_climb_out_of_the_shipped_folder(tmp_path):
    """A name that is not a file is looked up among the shipped
    scenarios only: 'sweeps/payload_gain' read a sweep specification as
    a scenario (and '../' climbed out of the folder)."""
    for name in ("sweeps/payload_gain", "../mechanisms/paper_lift"):
        done = run_cli("run", name, "--out", tmp_path / "out")
        assert done.returncode == 2
        assert f"unknown scenario {name!r}: the shipped ones are" in \
            one_line(done)
