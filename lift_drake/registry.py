"""A name -> factory registry, shared by the models and the controllers.

Entries name their factory as ``"module:function"`` and are imported only
when used, so listing the names costs nothing and a new entry is one line.
"""

import importlib
from dataclasses import dataclass

from lift_drake.errors import check_choice


@dataclass(frozen=True)
class Entry:
    name: str
    factory: str
    """``"package.module:callable"``."""
    description: str

    def load(self):
        module, attribute = self.factory.split(":")
        return getattr(importlib.import_module(module), attribute)


class Registry:
    """Ordered entries by name; ``get`` raises a one-line UserError for an
    unknown name, listing the known ones."""

    def __init__(self, kind: str, *entries: Entry):
        self.kind = kind
        self._entries = {entry.name: entry for entry in entries}

    def names(self, where=None) -> tuple[str, ...]:
        """The registered names, in order; ``where``: only those whose
        factory satisfies it (e.g. ``lambda model: model.gives_loads``)."""
        return tuple(name for name in self._entries
                     if where is None or where(self.get(name)))

    def __contains__(self, name) -> bool:
        return name in self._entries

    def entry(self, name: str) -> Entry:
        check_choice(self.kind, name, self._entries)
        return self._entries[name]

    def get(self, name: str):
        """The factory registered as ``name``."""
        return self.entry(name).load()
