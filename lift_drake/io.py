"""Atomic file output: an interrupted run never leaves a truncated file."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

from lift_drake.errors import UserError


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_bytes_atomic(filename: str | Path, data: bytes) -> Path:
    """Writes ``data`` to a temporary file beside ``filename``, then renames
    it into place, so readers see either the old file or the whole new one."""
    path = Path(filename)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.",
                               suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            f.write(data)
        os.chmod(tmp, 0o666 & ~_umask())   # mkstemp makes files 0600
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise
    return path


def write_text_atomic(filename: str | Path, text: str) -> Path:
    """Text version of write_bytes_atomic (UTF-8)."""
    return write_bytes_atomic(filename, text.encode("utf-8"))


class ConfigError(UserError):
    """A configuration file that cannot be read; the message is one line."""


def load_named_yaml(schema, name_or_path, shipped: Path, kind: str,
                    exclude: tuple = ()):
    """(object, path): ``schema`` read from a .yaml file, or from the one
    shipped in ``shipped`` whose stem is ``name_or_path``; an unknown name
    is a one-line error listing the shipped ones. An object whose ``name``
    is still its schema's default takes the file's stem."""
    path = Path(name_or_path)
    if path.suffix not in (".yaml", ".yml"):
        path = shipped / f"{name_or_path}.yaml"
        if not path.is_file():
            names = sorted(p.stem for p in shipped.glob("*.yaml")
                           if p.stem not in exclude)
            raise ConfigError(
                f"unknown {kind} {str(name_or_path)!r}: the shipped ones are "
                f"{', '.join(names)}, or give a .yaml file")
    data = load_yaml_typed(schema, path)
    if getattr(data, "name", None) == getattr(schema(), "name", None):
        data.name = path.stem
    return data, path


def load_yaml_typed(schema, filename: str | Path, child_name: str | None = None):
    """``pydrake.common.yaml.yaml_load_typed`` with one-line errors.

    Unknown keys, values of the wrong type and unreadable files raise
    ``ConfigError`` naming the file, instead of a traceback from deep inside
    the YAML loader.
    """
    from pydrake.common.yaml import yaml_load_typed

    path = Path(filename)
    if not path.is_file():
        raise ConfigError(f"{path}: no such file")
    try:
        return yaml_load_typed(schema=schema, filename=str(path),
                               child_name=child_name)
    except Exception as e:  # the loader raises several types
        message = " ".join(str(e).split())
        raise ConfigError(f"{path}: {message}") from None
