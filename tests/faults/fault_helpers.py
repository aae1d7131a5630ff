"""What the fault tests share: running the command line as a user does,
and reading its one-line error."""

import subprocess
import sys
from pathlib import Path

CLI = [sys.executable, "-m", "lift_drake.cli"]


def run_cli(*args, timeout=300, cwd=None, **kwargs):
    """``lift-drake ARGS`` in a subprocess: its CompletedProcess."""
    return subprocess.run([*CLI, *map(str, args)], capture_output=True,
                          text=True, timeout=timeout, cwd=cwd, **kwargs)


def one_line(done) -> str:
    """The command's one error line (``lift-drake: error: ...`` or ``...:
    run failed: ...``), checking there is exactly one and no traceback."""
    lines = done.stderr.strip().splitlines()
    assert "Traceback" not in done.stderr, done.stderr
    errors = [line for line in lines if line.startswith("lift-drake: ")
              and "warning" not in line and "waiting for" not in line]
    assert len(errors) == 1, done.stderr
    return errors[0]


def scenario_file(folder: Path, text: str, name: str = "case.yaml") -> Path:
    path = Path(folder) / name
    path.write_text(text)
    return path


def earlier_output(folder: Path, kind: str, files: dict) -> None:
    """An output folder that lift_drake wrote (its marker and manifest),
    holding ``files`` (name -> text), as an earlier command leaves it."""
    from lift_drake.outputs import open_output

    with open_output(folder, kind) as out:
        for name, text in files.items():
            out.write_text(name, text)
