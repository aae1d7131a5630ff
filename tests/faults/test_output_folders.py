"""The tool deletes or replaces only what it wrote, and writes only inside
its output folder (``lift_drake.outputs``): the release blockers of data
loss and of folders that are not the tool's."""

import json
import os
import time

import pytest

from fault_helpers import earlier_output, one_line, run_cli
from lift_drake.errors import UserError
from lift_drake.outputs import MARKER, open_output

pytestmark = pytest.mark.timing      # rerun beside a load in .ci/run


def test_a_campaign_never_deletes_a_users_folder(tmp_path):
    """The reported loss: ``mkdir -p c/mydata; echo x >
    c/mydata/thesis.tex; lift-drake campaign --duration 1 --out c`` left
    no thesis.tex, exit 0. Now it is refused before any run, in one line
    naming the foreign entry, and the folder is as it was."""
    out = tmp_path / "c"
    (out / "mydata").mkdir(parents=True)
    (out / "mydata" / "thesis.tex").write_text("x")
    start = time.perf_counter()
    done = run_cli("campaign", "--duration", "1", "--out", out)
    assert done.returncode == 2
    line = one_line(done)
    assert "'mydata'" in line and "not a lift_drake output folder" in line
    assert time.perf_counter() - start < 60      # refused up front
    assert (out / "mydata" / "thesis.tex").read_text() == "x"
    assert sorted(os.listdir(out)) == ["mydata"]
    assert sorted(os.listdir(tmp_path)) == ["c"]


@pytest.mark.parametrize("command", [
    ["run", "A1", "--duration", "0.1"],
    ["analyze", "A1"],
    ["loads", "B1", "--duration", "0.05", "--points", "2"],
    ["statics", "--points", "2"],
    ["sweep", "payload_offset"],
    ["tune", "too_fast"],
])
def test_every_command_refuses_a_folder_of_foreign_files(tmp_path, command):
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    done = run_cli(*command, "--out", out, timeout=600)
    assert done.returncode == 2, done.stderr
    assert "'notes.txt'" in one_line(done)
    assert sorted(os.listdir(out)) == ["notes.txt"]
    assert (out / "notes.txt").read_text() == "mine"


def test_a_foreign_file_inside_a_tool_folder_is_named(tmp_path):
    """A user's file dropped into an earlier output is not replaced: the
    next campaign (which replaces the whole result) is refused, naming
    it, and the earlier result stays."""
    out = tmp_path / "campaign"
    earlier_output(out, "campaign", {"tables.md": "earlier",
                                     "figures/fig04_bar.png": "png"})
    (out / "figures" / "my_sketch.png").write_text("mine")
    with pytest.raises(UserError, match="'figures/my_sketch.png', which "
                       "lift_drake did not write"):
        with open_output(out, "campaign"):
            pass
    assert (out / "figures" / "my_sketch.png").read_text() == "mine"
    assert (out / "tables.md").read_text() == "earlier"


@pytest.mark.parametrize("out", [".", "/", "..", "~"])
def test_the_working_root_and_home_folders_are_refused_up_front(tmp_path,
                                                                out):
    """``--out .`` ran a whole campaign, then failed with 'Device or
    resource busy' and left an empty '..old-*' folder; ``--out /`` the
    same. Refused at once, nothing written."""
    work, home, caches = (tmp_path / name for name in ("work", "home",
                                                        "caches"))
    for folder in (work, home):
        folder.mkdir()
    # The libraries' own caches (matplotlib's) go elsewhere: the check is
    # that lift_drake writes nothing.
    env = {**os.environ, "HOME": str(home), "MPLCONFIGDIR": str(caches),
           "XDG_CACHE_HOME": str(caches)}
    start = time.perf_counter()
    done = run_cli("campaign", "--duration", "1", "--out",
                   str(home) if out == "~" else out, cwd=work, env=env)
    assert done.returncode == 2
    line = one_line(done)
    assert any(word in line for word in ("working folder", "root folder",
                                         "home folder", "contains"))
    assert time.perf_counter() - start < 30
    assert os.listdir(work) == [] and os.listdir(home) == []
    assert sorted(p for p in os.listdir(tmp_path) if p != "caches") == \
        ["home", "work"]


def test_a_folder_of_another_kind_is_refused(tmp_path):
    """A campaign must not replace a folder of runs, which is the tool's
    but holds other results."""
    out = tmp_path / "runs"
    earlier_output(out, "runs", {"A1_minimal.csv": "t,h\n"})
    with pytest.raises(UserError, match="holds lift_drake's runs output"):
        with open_output(out, "campaign"):
            pass
    assert (out / "A1_minimal.csv").read_text() == "t,h\n"


def test_an_earlier_result_of_the_same_kind_is_reused_and_replaced(
        tmp_path):
    """What the tool wrote it may replace: a second run adds its CSV; a
    campaign's publication replaces the whole earlier result, removing
    its files that the new one no longer has."""
    out = tmp_path / "campaign"
    earlier_output(out, "campaign", {"tables.md": "old", "old.csv": "x"})
    with open_output(out, "campaign") as folder:
        with folder.transaction(replace=True) as staging:
            staging.write_text("tables.md", "new")
            staging.write_text("figures/fig04_bar.png", "png")
    assert sorted(os.listdir(out)) == [MARKER, "figures", "tables.md"]
    assert (out / "tables.md").read_text() == "new"
    with open_output(out, "campaign") as folder:   # all of it the tool's
        assert folder.files == {"tables.md", "figures/",
                                "figures/fig04_bar.png"}


KILLED_PUBLICATION = """
import os, signal, sys
import lift_drake.outputs as outputs
from lift_drake.outputs import open_output

real, calls = os.replace, []

def replace(source, target):
    calls.append(target)
    if str(target).endswith("b.csv"):
        os.kill(os.getpid(), signal.SIGKILL)   # between the two renames
    return real(source, target)

with open_output(sys.argv[1], "loads") as folder:
    with folder.transaction() as staging:
        staging.write_text("a.csv", "new a")
        staging.write_text("b.csv", "new b")
        outputs.os.replace = replace
"""


def test_a_publication_cut_short_is_finished_by_the_next_command(tmp_path):
    """A SIGKILL between the renames of a publication leaves half of the
    new result in place: its journal lets the next command on the folder
    finish it, so the folder then holds the whole new result."""
    import subprocess
    import sys

    out = tmp_path / "loads"
    earlier_output(out, "loads", {"a.csv": "old a", "b.csv": "old b"})
    done = subprocess.run([sys.executable, "-c", KILLED_PUBLICATION,
                           str(out)], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == -9, done.stderr
    assert (out / "a.csv").read_text() == "new a"       # the mix a kill
    assert (out / "b.csv").read_text() == "old b"       # leaves
    assert (out / MARKER / "journal.json").exists()
    with open_output(out, "loads"):
        pass
    assert (out / "a.csv").read_text() == "new a"
    assert (out / "b.csv").read_text() == "new b"
    assert not (out / MARKER / "journal.json").exists()
    assert not list((out / MARKER).glob("staging-*"))


def test_a_run_writes_its_csv_in_its_own_folder_only(tmp_path):
    out = tmp_path / "runs"
    done = run_cli("run", "A1", "--duration", "0.2", "--out", out)
    assert done.returncode == 0, done.stderr
    assert sorted(os.listdir(out)) == [MARKER, "A1_minimal.csv"]
    assert sorted(os.listdir(tmp_path)) == ["runs"]
    description = json.loads((out / MARKER / "output.json").read_text())
    assert description["kind"] == "runs"
    assert description["written_by"] == "lift_drake"
