"""Reading the user's files and writing ours, safely.

Writing: ``write_bytes_atomic`` writes a temporary file and renames it into
place, so an interrupted run never leaves a truncated file; it writes
through a symlink at the symlink's target and refuses special files.
``write_owned_file`` also refuses to replace a file that lift_drake did not
write (one without its signature line). Output folders are
``lift_drake.outputs``'.

Reading: ``load_yaml_typed`` reads a YAML file into a dataclass with
one-line errors, after checks that keep a bad file from hanging or crashing
the loader (``check_yaml_text``): a regular file of at most
``MAX_YAML_BYTES``, valid UTF-8, nesting at most ``MAX_YAML_DEPTH`` deep,
no duplicate keys and no anchors or aliases.
"""

from __future__ import annotations

import os
import stat
import tempfile
from pathlib import Path

from lift_drake.errors import UserError


class OutputPathError(UserError):
    """An output path lift_drake must not write."""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


_KINDS = ((stat.S_ISFIFO, "a FIFO (named pipe)"),
          (stat.S_ISCHR, "a character device"),
          (stat.S_ISBLK, "a block device"), (stat.S_ISSOCK, "a socket"))


def special_kind(mode: int) -> str | None:
    """What a special file of ``st_mode`` is ('a FIFO ...'), None for a
    regular file or a folder."""
    for test, name in _KINDS:
        if test(mode):
            return name
    return None


def write_target(filename: str | Path) -> Path:
    """The path a write of ``filename`` lands on: ``filename`` itself, or
    the target of a symlink to a regular file (written there, the link
    kept). Raises OutputPathError for a folder, a special file (a FIFO, a
    device, a socket) and a symlink to nothing."""
    path = Path(filename)
    if path.is_symlink():
        target = Path(os.path.realpath(path))
        if not target.exists():
            raise OutputPathError(
                f"cannot write {path}: it is a symlink to {target}, which "
                "does not exist")
        path = target
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        return path
    if stat.S_ISDIR(mode):
        raise OutputPathError(f"cannot write {path}: it is a folder")
    kind = special_kind(mode)
    if kind is not None:
        raise OutputPathError(
            f"cannot write {path}: it is {kind}, not a regular file")
    return path


def write_bytes_atomic(filename: str | Path, data: bytes,
                       temporary_folder: str | Path | None = None) -> Path:
    """Writes ``data`` to a temporary file, then renames it into place, so
    readers see either the old file or the whole new one. A symlink to a
    regular file is written at its target; a folder, a special file and a
    dangling symlink are refused (``write_target``). The temporary file
    lives in ``temporary_folder`` (on the same file system; default: beside
    the file). A replaced file keeps its permissions."""
    path = write_target(filename)
    path.parent.mkdir(parents=True, exist_ok=True)
    try:
        mode = stat.S_IMODE(os.stat(path).st_mode)
    except FileNotFoundError:
        mode = 0o666 & ~_umask()       # mkstemp makes files 0600
    fd, tmp = tempfile.mkstemp(
        dir=temporary_folder or path.parent, prefix=f".{path.name}.",
        suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def write_text_atomic(filename: str | Path, text: str,
                      temporary_folder: str | Path | None = None) -> Path:
    """Text version of write_bytes_atomic (UTF-8)."""
    return write_bytes_atomic(filename, text.encode("utf-8"),
                              temporary_folder)


SIGNATURE_BYTES = 4096
"""How far into an existing file ``write_owned_file`` looks for the
signature line."""


def check_owned_file(filename: str | Path, signature: bytes) -> Path:
    """The path a write of ``filename`` lands on (``write_target``), if
    lift_drake may replace what is there: nothing, or a file whose first
    SIGNATURE_BYTES hold ``signature``, the line lift_drake writes into
    every file of that kind; else a one-line OutputPathError. Called
    before a command's work, and again at the write."""
    path = write_target(filename)
    if path.exists():
        with open(path, "rb") as f:
            head = f.read(SIGNATURE_BYTES)
        if signature not in head:
            raise OutputPathError(
                f"cannot write {filename}: {path} exists and lift_drake did "
                "not write it (it replaces only its own files): remove it "
                "or give another name")
    return path


def write_owned_file(filename: str | Path, data: bytes,
                     signature: bytes) -> Path:
    """``write_bytes_atomic`` for a file named on the command line
    (``write-sdf --out F``, ``run --html F``), replacing only a file of
    lift_drake's (``check_owned_file``); ``data`` carries ``signature``."""
    if signature not in data[:SIGNATURE_BYTES]:
        raise ValueError("the data does not carry its own signature")
    return write_bytes_atomic(check_owned_file(filename, signature), data)


class ConfigError(UserError):
    """A configuration file that cannot be read; the message is one line."""


MAX_YAML_BYTES = 1 << 20
"""The largest YAML input (1 MiB): every scenario, specification and
mechanism the project ships is below 10 kB; Drake's loader takes about
4 s per MiB and grows faster than linearly (a 5 MB file: 22 s, 50 MB:
more than 15 minutes)."""
MAX_YAML_DEPTH = 32
"""The deepest nesting of YAML collections accepted (the deepest schema,
a sweep's field distributions, is 4 deep); far deeper nesting exhausts
the C++ loader's stack."""


def read_input_file(path: Path, kind: str = "file") -> str:
    """The text of the user's input file ``path``: a regular file (a
    symlink is followed) of at most MAX_YAML_BYTES, in UTF-8. A FIFO or a
    device would block or never end: refused, as a folder or a missing
    file is, in one line."""
    try:
        mode = os.stat(path).st_mode
    except FileNotFoundError:
        raise ConfigError(f"{path}: no such file") from None
    except OSError as e:
        raise ConfigError(f"{path}: {e.strerror}") from None
    if stat.S_ISDIR(mode):
        raise ConfigError(f"{path}: is a folder, not a {kind}")
    special = special_kind(mode)
    if special is not None:
        raise ConfigError(f"{path}: is {special}, not a regular file")
    size = os.stat(path).st_size
    if size > MAX_YAML_BYTES:
        raise ConfigError(
            f"{path}: {size:,} bytes is too large: a {kind} may hold at most "
            f"{MAX_YAML_BYTES:,} bytes (1 MiB)")
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_YAML_BYTES + 1)
    except OSError as e:
        raise ConfigError(f"{path}: {e.strerror}") from None
    if len(data) > MAX_YAML_BYTES:     # grew, or a /proc-like file
        raise ConfigError(f"{path}: is larger than {MAX_YAML_BYTES:,} "
                          "bytes (1 MiB), the most a {kind} may hold")
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data[:e.start].count(b"\n") + 1
        raise ConfigError(f"{path}: line {line}: byte 0x{data[e.start]:02x} "
                          "is not UTF-8 text") from None


class _Collection:
    """A YAML mapping or sequence being read (``check_yaml_text``)."""

    def __init__(self, mapping: bool, path: str):
        self.mapping, self.path = mapping, path
        self.awaiting_key = mapping
        self.keys = {}          # key -> its line
        self.key = ""           # the mapping's present key
        self.index = 0          # the sequence's present item

    def child_path(self) -> str:
        return (f"{self.path}{self.key}." if self.mapping
                else f"{self.path}[{self.index}].")

    def value_done(self) -> None:
        if self.mapping:
            self.awaiting_key = True
        else:
            self.index += 1


def check_yaml_text(text: str, where: str) -> bool:
    """Raises a one-line ConfigError (prefixed by ``where``) for YAML that
    Drake's loader would silently misread or could not survive: a key
    given twice in one mapping (the loader keeps the last; named with both
    lines), anchors and aliases (a few lines can expand to gigabytes),
    nesting deeper than MAX_YAML_DEPTH, more than one document, and text
    that is not YAML. Read as PyYAML's event stream, without recursion.
    Returns whether the text holds anything (not only comments)."""
    import yaml

    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    open_collections: list[_Collection] = []
    documents = 0
    content = False
    try:
        for event in yaml.parse(text, Loader=loader):
            content = content or isinstance(
                event, (yaml.ScalarEvent, yaml.CollectionStartEvent))
            line = event.start_mark.line + 1
            top = open_collections[-1] if open_collections else None
            if isinstance(event, yaml.DocumentStartEvent):
                documents += 1
                if documents > 1:
                    raise ConfigError(
                        f"{where}: line {line}: a second YAML document "
                        "(---): give one document per file")
            elif isinstance(event, yaml.AliasEvent) or \
                    getattr(event, "anchor", None) is not None:
                raise ConfigError(
                    f"{where}: line {line}: YAML anchors and aliases "
                    "(&name, *name) are refused: write the values out")
            elif isinstance(event, yaml.ScalarEvent):
                if top is not None and top.awaiting_key:
                    if event.value in top.keys:
                        raise ConfigError(
                            f"{where}: key {top.path + event.value!r} is "
                            f"given twice, on lines {top.keys[event.value]} "
                            f"and {line}: give it once")
                    top.keys[event.value] = line
                    top.key, top.awaiting_key = event.value, False
                elif top is not None:
                    top.value_done()
            elif isinstance(event, yaml.CollectionStartEvent):
                if len(open_collections) >= MAX_YAML_DEPTH:
                    raise ConfigError(
                        f"{where}: line {line}: nesting deeper than "
                        f"{MAX_YAML_DEPTH} levels is refused")
                if top is not None and top.awaiting_key:
                    top.key, top.awaiting_key = "?", False  # a complex key
                open_collections.append(_Collection(
                    isinstance(event, yaml.MappingStartEvent),
                    top.child_path() if top is not None else ""))
            elif isinstance(event, yaml.CollectionEndEvent):
                open_collections.pop()
                if open_collections:
                    open_collections[-1].value_done()
    except yaml.YAMLError as e:
        mark = getattr(e, "problem_mark", None)
        place = f"line {mark.line + 1}: " if mark is not None else ""
        problem = getattr(e, "problem", None) or str(e)
        raise ConfigError(f"{where}: {place}not valid YAML: "
                          f"{' '.join(str(problem).split())}") from None
    return content


def load_named_yaml(schema, name_or_path, shipped: Path, kind: str,
                    exclude: tuple = ()):
    """(object, path): ``schema`` read from a .yaml file, or from the one
    shipped in ``shipped`` whose stem is ``name_or_path``; an unknown name
    is a one-line error listing the shipped ones. An object whose ``name``
    is still its schema's default takes the file's stem (its characters
    outside a name's, ``outputs.check_name``, replaced by '_')."""
    from lift_drake.outputs import name_from_stem

    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        names = sorted(p.stem for p in shipped.glob("*.yaml")
                       if p.stem not in exclude)
        if str(name_or_path) not in names:
            raise ConfigError(
                f"unknown {kind} {str(name_or_path)!r}: the shipped ones are "
                f"{', '.join(names)}, or give a .yaml file")
        path = shipped / f"{name_or_path}.yaml"
    data = load_yaml_typed(schema, path, kind=kind)
    if getattr(data, "name", None) == getattr(schema(), "name", None):
        data.name = name_from_stem(path.stem)
    return data, path


def load_yaml_typed(schema, filename: str | Path,
                    child_name: str | None = None, kind: str = "file"):
    """``pydrake.common.yaml.yaml_load_typed`` with one-line errors.

    The file is checked first (``read_input_file``, ``check_yaml_text``:
    its size, encoding, nesting, duplicate keys); then unknown keys, values
    of the wrong type and unreadable files raise ``ConfigError`` naming the
    file, instead of a traceback from deep inside the YAML loader.
    """
    from pydrake.common.yaml import yaml_load_typed

    path = Path(filename)
    text = read_input_file(path, kind)
    if not check_yaml_text(text, str(path)):
        text = "{}"                   # an empty file: every default
    try:
        return yaml_load_typed(schema=schema, data=text,
                               child_name=child_name)
    except Exception as e:  # the loader raises several types
        message = " ".join(str(e).split())
        if "unknown to the schema" in message:
            import yaml

            data = yaml.safe_load(text)
            if child_name is not None and isinstance(data, dict):
                data = data.get(child_name)
            found = unknown_key(schema, data)
            if found:
                message = found
        raise ConfigError(f"{path}: {message}") from None


def _schema_fields(schema) -> dict | None:
    """name -> type of a dataclass's or a Drake config's fields; None for
    anything else."""
    import dataclasses
    import typing

    if dataclasses.is_dataclass(schema):
        hints = typing.get_type_hints(schema)
        return {f.name: hints.get(f.name, f.type)
                for f in dataclasses.fields(schema)}
    fields = getattr(schema, "__fields__", None)
    if isinstance(fields, tuple):
        return {f.name: f.type for f in fields}
    return None


def unknown_key(schema, data, prefix: str = "") -> str | None:
    """The first key of ``data`` (parsed YAML) that ``schema`` does not
    have, as a one-line message naming its section and the nearest known
    key ('lift.inertia.load_mas: unknown; did you mean load_mass?');
    None if none is found."""
    import difflib
    import typing

    fields = _schema_fields(schema)
    if fields is None or not isinstance(data, dict):
        return None
    for key, value in data.items():
        where = f"{prefix}{key}"
        if key not in fields:
            close = difflib.get_close_matches(str(key), list(fields), n=1)
            return (f"{where}: unknown" + (f"; did you mean {close[0]}?"
                                           if close else "")
                    + f" (the keys of {prefix.rstrip('.') or 'the file'}: "
                    + ", ".join(fields) + ")")
        kind = fields[key]
        inner = [kind, *typing.get_args(kind)]       # Optional[...], list[...]
        for candidate in inner:
            if isinstance(value, list):
                for k, item in enumerate(value):
                    found = unknown_key(candidate, item, f"{where}[{k}].")
                    if found:
                        return found
            else:
                found = unknown_key(candidate, value, f"{where}.")
                if found:
                    return found
    return None
