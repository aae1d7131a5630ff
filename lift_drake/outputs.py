"""Where lift_drake writes, and what it may delete or replace.

The rules (docs/guide/commands.md, "Exit statuses and errors", states them too):

* **Output folders are marked.** Every command writes into an output
  folder (``--out DIR``) that it marks as lift_drake's with a hidden folder
  ``.lift_drake/`` holding ``output.json`` (the kind of output: campaign,
  runs, sweep ...; the version that wrote it), ``files`` (every file and
  folder the tool wrote there, appended before it is written) and
  ``lock``. A command writes into a folder that is new, empty, or
  lift_drake's of the same kind whose every entry the tool wrote; any
  other folder is refused in one line naming its first foreign entry, so
  a user's own files are never deleted or replaced. The root, the working
  folder, the home folder and any folder that contains one of them are
  refused before any work.
* **Names stay inside.** Output file names come from validated names
  (``check_name``: letters, digits, ``_ - + .``, at most 64 characters);
  every path is checked to lie inside its output folder.
* **One writer at a time.** A command holds an OS lock (``flock``) on the
  folder while it writes; a second command on the same folder waits for
  it and says so. The lock goes with the process, however it ends.
* **Nothing half-written, nothing mixed.** Every file is written to a
  temporary file inside ``.lift_drake/`` and renamed into place. The
  files of one result (a campaign, a run's CSV, a study's tables and
  figures) are staged in ``.lift_drake/`` and renamed in together, after
  a journal that lets the next command on the folder finish a
  publication that a SIGKILL cut short; the signals a command stops on
  (SIGINT and ``errors.STOP_SIGNALS``) wait for those few renames.

A file named on the command line (``write-sdf --out F``, ``run --html F``)
is written by ``io.write_owned_file``: atomically, through a symlink at its
target, replacing only a file that carries lift_drake's signature line.
"""

from __future__ import annotations

import fcntl
import json
import os
import re
import shutil
import signal
import sys
import tempfile
from contextlib import contextmanager
from pathlib import Path

from lift_drake.errors import STOP_SIGNALS, UserError
from lift_drake.io import OutputPathError, write_bytes_atomic

NAME_PATTERN = re.compile(r"[A-Za-z0-9][A-Za-z0-9_.+-]{0,63}")
NAME_RULE = ("1 to 64 characters: letters, digits, '_', '-', '+' and '.', "
             "starting with a letter or digit")
"""The form of every name that goes into a file name (a scenario's, a
sweep's, a specification's)."""


def check_name(field: str, value) -> None:
    """Raises a one-line UserError unless ``value`` is a valid name
    (``NAME_RULE``): it becomes part of output file names, so a path
    separator, '..', a control or a bidirectional character must not get
    there."""
    if not isinstance(value, str) or NAME_PATTERN.fullmatch(value) is None:
        raise UserError(f"{field} = {value!r} is invalid: must be "
                        f"{NAME_RULE} (it names output files)")


def name_from_stem(stem: str) -> str:
    """A valid name from a file's stem: the characters outside the name's
    replaced by '_', cut to 64 ('custom' if nothing is left)."""
    name = re.sub(r"[^A-Za-z0-9_.+-]", "_", stem).lstrip("_.+-")[:64]
    return name or "custom"


MARKER = ".lift_drake"
"""The hidden folder that marks an output folder as lift_drake's."""
KINDS = ("campaign", "runs", "analysis", "tuning", "loads", "statics",
         "sweep", "comparison", "chain", "stability")
"""The kinds of output folder; a folder of one kind is refused to a command
that writes another (a campaign must not replace a folder of runs)."""
PUBLISH_SIGNALS = (signal.SIGINT, *(getattr(signal, name)
                                    for name in STOP_SIGNALS))


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("lift_drake")
    except PackageNotFoundError:
        return "unknown"


def check_output_location(path: str | Path) -> Path:
    """Raises a one-line OutputPathError for a folder no command may write
    into as its output folder: the root, the working folder, the home
    folder or any folder containing one of them, and an existing
    non-folder. Returns the path."""
    path = Path(path)
    resolved = path.resolve()
    for name, special in (("the working folder", Path.cwd().resolve()),
                          ("the home folder", Path.home().resolve())):
        if resolved == special or resolved in special.parents:
            what = ("the root folder" if resolved == Path(resolved.anchor)
                    else name if resolved == special
                    else f"a folder that contains {name}")
            raise OutputPathError(
                f"--out {path} is {what}: an output folder is replaced by "
                "what a command writes, so give a folder of its own (e.g. "
                "output/NAME)")
    if resolved == Path(resolved.anchor):
        raise OutputPathError(f"--out {path} is the root folder: give a "
                              "folder of its own")
    if path.exists() and not path.is_dir():
        raise OutputPathError(f"--out {path} is invalid: it exists and is "
                              "not a folder")
    return path


def _relative(relative) -> str:
    """A relative path as the manifest writes it ('a/b.csv'); refuses one
    that is absolute or climbs out ('..')."""
    parts = Path(relative).parts
    if not parts or Path(relative).is_absolute() or any(
            part in ("..", ".", "") for part in parts) or parts[0] == MARKER:
        raise OutputPathError(f"{str(relative)!r} is not a path inside an "
                              "output folder")
    if any("\n" in part or "\r" in part for part in parts):
        raise OutputPathError(f"{str(relative)!r} holds a line break")
    return "/".join(parts)


@contextmanager
def _signals_held():
    """The publish signals held back (delivered on exit) in the main
    thread: a publication's few renames are not cut in the middle."""
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return
    old = signal.pthread_sigmask(signal.SIG_BLOCK, PUBLISH_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


class OutputFolder:
    """An output folder of lift_drake's, open for writing (module
    docstring): checked, marked and locked by ``open_output``."""

    def __init__(self, path: Path, kind: str):
        self.path = path
        self.kind = kind
        self.marker = path / MARKER
        self.temporary = self.marker / "tmp"
        self._manifest = self.marker / "files"
        self._journal = self.marker / "journal.json"
        self._lock_fd = None
        self.files: set[str] = set()
        self._users = 0

    # --- opening ------------------------------------------------------

    def _open(self, wait: bool, announce) -> None:
        path = self.path
        try:
            path.mkdir(parents=True, exist_ok=True)
        except OSError as e:
            raise OutputPathError(f"cannot write into {path}: "
                                  f"{e.strerror}") from None
        entries = sorted(os.listdir(path))
        if entries and MARKER not in entries:
            raise OutputPathError(
                f"cannot write into {path}: it holds {entries[0]!r} and is "
                f"not a lift_drake output folder (no {MARKER} marker); "
                "lift_drake deletes or replaces only what it wrote: give a "
                "new or empty folder")
        try:
            self.marker.mkdir(exist_ok=True)
            self._lock(wait, announce)
        except OSError as e:
            raise OutputPathError(f"cannot write into {path}: "
                                  f"{e.strerror}") from None
        try:
            self._check_kind(bool(entries))
            self._read_manifest()
            self._finish_publication()
            self._check_entries()
            shutil.rmtree(self.temporary, ignore_errors=True)
            for stale in self.marker.glob("staging-*"):
                shutil.rmtree(stale, ignore_errors=True)
            self.temporary.mkdir(exist_ok=True)
        except BaseException:
            self.close()
            raise

    def _lock(self, wait: bool, announce) -> None:
        fd = os.open(self.marker / "lock", os.O_RDWR | os.O_CREAT
                     | os.O_CLOEXEC, 0o666)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = os.pread(fd, 200, 0).decode(errors="replace").strip()
            holder = holder or "another process"
            if not wait:
                os.close(fd)
                raise OutputPathError(
                    f"cannot write into {self.path}: {holder} is writing "
                    "it") from None
            announce(f"lift-drake: waiting for {holder}, which is writing "
                     f"{self.path} ...")
            try:
                fcntl.flock(fd, fcntl.LOCK_EX)
            except BaseException:
                os.close(fd)
                raise
        os.ftruncate(fd, 0)
        command = " ".join(["lift-drake", *sys.argv[1:2]]) \
            if sys.argv and sys.argv[0].endswith(("lift-drake", "cli.py",
                                                   "__main__.py")) \
            else "a lift_drake process"
        os.pwrite(fd, f"process {os.getpid()} ({command})".encode(), 0)
        self._lock_fd = fd

    def _check_kind(self, had_entries: bool) -> None:
        description = self.marker / "output.json"
        if description.is_file():
            try:
                kind = json.loads(description.read_text()).get("kind")
            except (OSError, ValueError, AttributeError):
                kind = None
            if kind != self.kind:
                raise OutputPathError(
                    f"cannot write {self.kind} output into {self.path}: it "
                    f"holds lift_drake's {kind or 'unknown'} output; give "
                    "another folder")
        elif had_entries and any(p.name != MARKER
                                 for p in self.path.iterdir()):
            raise OutputPathError(
                f"cannot write into {self.path}: its {MARKER} marker says "
                "nothing of what it holds: give a new or empty folder")
        write_bytes_atomic(description, json.dumps(
            {"written_by": "lift_drake", "version": _version(),
             "kind": self.kind}, indent=1).encode(), self.marker)

    def _read_manifest(self) -> None:
        self.files = set()
        if self._manifest.is_file():
            for line in self._manifest.read_text().splitlines():
                sign, _, name = line.partition(" ")
                if sign == "+":
                    self.files.add(name)
                elif sign == "-":
                    self.files.discard(name)
        self._write_manifest()        # compacted

    def _write_manifest(self) -> None:
        write_bytes_atomic(self._manifest, "".join(
            f"+ {name}\n" for name in sorted(self.files)).encode(),
            self.marker)

    def _check_entries(self) -> None:
        """Every entry but the marker is one the tool wrote."""
        for top, folders, files in os.walk(self.path):
            here = Path(top).relative_to(self.path)
            if here == Path("."):
                folders[:] = [f for f in folders if f != MARKER]
            folders.sort()
            for name in sorted(folders) + sorted(files):
                relative = (here / name).as_posix()
                key = relative + ("/" if name in folders else "")
                if key not in self.files:
                    raise OutputPathError(
                        f"cannot write into {self.path}: it holds "
                        f"{relative!r}, which lift_drake did not write; it "
                        "deletes or replaces only what it wrote: move that "
                        "away or give another folder")

    def close(self) -> None:
        if self._lock_fd is not None:
            os.close(self._lock_fd)       # releases the lock
            self._lock_fd = None

    # --- writing -------------------------------------------------------

    def file(self, relative) -> Path:
        """The path of ``relative`` inside the folder, checked to lie in
        it, registered as the tool's (with its folders) before it is
        written; its folder made."""
        name = _relative(relative)
        target = self.path / name
        if not target.resolve().is_relative_to(self.path.resolve()):
            raise OutputPathError(f"{target} lies outside {self.path}")
        parts = name.split("/")
        new = [f"{'/'.join(parts[:k])}/" for k in range(1, len(parts))]
        new.append(name)
        new = [n for n in new if n not in self.files]
        if new:
            with open(self._manifest, "a") as manifest:
                manifest.write("".join(f"+ {n}\n" for n in new))
            self.files.update(new)
        target.parent.mkdir(parents=True, exist_ok=True)
        return target

    def write_bytes(self, relative, data: bytes) -> Path:
        """Writes one file of the folder atomically."""
        return write_bytes_atomic(self.file(relative), data, self.temporary)

    def write_text(self, relative, text: str) -> Path:
        return self.write_bytes(relative, text.encode("utf-8"))

    def inside(self, path) -> str | None:
        """``path`` relative to this folder if it lies inside it, else
        None."""
        try:
            return Path(path).resolve().relative_to(
                self.path.resolve()).as_posix()
        except ValueError:
            return None

    def write_named(self, path, data: bytes, signature: bytes) -> Path:
        """A file named on the command line (``run --html F``): inside
        this folder, one of the folder's; elsewhere, written by
        ``io.write_owned_file`` (replacing only a file of ours)."""
        from lift_drake.io import write_owned_file

        relative = self.inside(path)
        if relative is not None:
            return self.write_bytes(relative, data)
        return write_owned_file(path, data, signature)

    def remove(self, relative) -> None:
        """Deletes a file the tool wrote there (nothing else)."""
        name = _relative(relative)
        if name in self.files:
            (self.path / name).unlink(missing_ok=True)
            with open(self._manifest, "a") as manifest:
                manifest.write(f"- {name}\n")
            self.files.discard(name)

    @contextmanager
    def transaction(self, replace: bool = False):
        """A staging folder (yielded as a ``Staging``) whose files are
        published together when the block ends without an error, and
        thrown away otherwise. ``replace``: the published files become the
        folder's whole content (a campaign); else they are added to it,
        replacing files of the same name."""
        staging = Path(tempfile.mkdtemp(prefix=f"staging-{os.getpid()}-",
                                        dir=self.marker))
        try:
            yield Staging(staging, self.path)
            self._publish(staging, replace)
        finally:
            shutil.rmtree(staging, ignore_errors=True)

    def _publish(self, staging: Path, replace: bool) -> None:
        names = []
        for top, folders, files in os.walk(staging):
            here = Path(top).relative_to(staging)
            names += [(here / name).as_posix() for name in files]
        old = self.marker / f"old-{os.getpid()}"
        write_bytes_atomic(self._journal, json.dumps({
            "staging": staging.name, "old": old.name, "replace": replace,
            "files": sorted(names)}).encode(), self.marker)
        with _signals_held():
            self._move_in(staging, sorted(names), replace, old)

    def _move_in(self, staging: Path, names: list, replace: bool,
                 old: Path) -> None:
        """The renames of a publication (again, after a cut: idempotent)."""
        if replace:
            old.mkdir(exist_ok=True)
            for entry in os.listdir(self.path):
                if entry != MARKER and not (staging / entry).exists() \
                        and entry not in {n.split("/")[0] for n in names}:
                    os.rename(self.path / entry, old / entry)
            for entry in os.listdir(self.path):
                if entry != MARKER and (staging / entry).exists():
                    os.rename(self.path / entry, old / entry)
        for name in names:
            source = staging / name
            if source.exists():
                os.replace(source, self.file(name))
        if replace:
            kept = set()
            for name in names:
                parts = name.split("/")
                kept.update(f"{'/'.join(parts[:k])}/"
                            for k in range(1, len(parts)))
                kept.add(name)
            self.files = kept
            self._write_manifest()
        self._journal.unlink(missing_ok=True)
        shutil.rmtree(old, ignore_errors=True)

    def _finish_publication(self) -> None:
        """Completes a publication a SIGKILL cut short (its journal is
        still there): the staged files were whole, so it goes forward."""
        if not self._journal.is_file():
            return
        try:
            journal = json.loads(self._journal.read_text())
            staging = self.marker / journal["staging"]
            old = self.marker / journal["old"]
        except (OSError, ValueError, KeyError, TypeError):
            self._journal.unlink(missing_ok=True)
            return
        if staging.is_dir():
            self._move_in(staging, journal.get("files", []),
                          bool(journal.get("replace")), old)
        self._journal.unlink(missing_ok=True)


class Staging:
    """Where a transaction's files are written before they are published
    (``OutputFolder.transaction``)."""

    def __init__(self, root: Path, final: Path):
        self.root = root
        """The staging folder: write anything under it."""
        self.final = final
        """The output folder the staged files are published into."""
        self.names: list[str] = []

    def file(self, relative) -> Path:
        """The staged path of ``relative`` (checked; its folder made)."""
        name = _relative(relative)
        self.names.append(name)
        path = self.root / name
        path.parent.mkdir(parents=True, exist_ok=True)
        return path

    def write_bytes(self, relative, data: bytes) -> Path:
        """Stages one file; returns where it will be published."""
        write_bytes_atomic(self.file(relative), data)
        return self.final / _relative(relative)

    def write_text(self, relative, text: str) -> Path:
        return self.write_bytes(relative, text.encode("utf-8"))

    def published(self) -> list[Path]:
        """Where the files named through ``file`` end up, in order."""
        return [self.final / name for name in self.names]


_OPEN: dict = {}
"""This process's open output folders, by resolved path: a function that
writes a folder its caller already holds reuses it (an flock taken twice
by one process on two descriptors would wait for itself)."""


def _stderr(message: str) -> None:
    print(message, file=sys.stderr, flush=True)


@contextmanager
def open_output(path: str | Path, kind: str, wait: bool = True,
                announce=_stderr):
    """The output folder ``path`` of ``kind`` (``KINDS``), open for
    writing inside the block: checked (``check_output_location``, the
    ownership rules of the module docstring), marked, locked (waiting for
    another writer when ``wait``, with a message through ``announce``).
    Opened again by the same process, it is the same OutputFolder."""
    if kind not in KINDS:
        raise ValueError(f"unknown output kind {kind!r}")
    path = check_output_location(path)
    key = str(path.resolve())
    folder = _OPEN.get(key)
    if folder is not None and folder.kind != kind:
        raise OutputPathError(f"cannot write {kind} output into {path}: "
                              f"this command writes its {folder.kind} "
                              "output there")
    if folder is None:
        folder = OutputFolder(path, kind)
        folder._open(wait, announce)
        _OPEN[key] = folder
    folder._users += 1
    try:
        yield folder
    finally:
        folder._users -= 1
        if folder._users == 0:
            folder.close()
            del _OPEN[key]


@contextmanager
def publish(path: str | Path, kind: str, replace: bool = False):
    """``open_output`` and one ``transaction`` of it: yields the Staging
    whose files are published together into ``path`` when the block ends
    without an error."""
    with open_output(path, kind) as folder, \
            folder.transaction(replace) as staging:
        yield staging
