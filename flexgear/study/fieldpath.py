"""Case fields addressed by path, for parameter studies (docs/study-format.md).

A path names one field, or several, of a case file's TOML data:

    engine.mean_speed_rpm         the key of a single table ([engine], [load], [solver], ...)
    mesh[first].backlash_mm       the key of the [[mesh]] item whose name is "first"
    drag[fifth_wheel].constant_Nm an item without a name by its gear ([[drag]])
    mesh[*].backlash_mm           that key of every [[mesh]] item
    mesh[2].backlash_mm           by position (from 0)
    shift                         a whole array of tables (the value is the list of tables)
    load                          a whole single table (the value is a table)

:func:`resolve` turns a path into the concrete targets it sets in one case's data
(``Target``: table kind, item index or None, key or None); :func:`assign` writes a
value there. Both reject what the case schema does not know — an unknown table, an
unknown key, an item no item is named like — with :class:`PathError`, whose message
the study loader prefixes with the study file, the axis and the value. Values are
in the case file's own units (the unit is in the key's name); the case loader
checks them afterwards like any case file.
"""
from __future__ import annotations

import copy
import re
from dataclasses import dataclass

from flexgear.model.case import schema

__all__ = ["PathError", "Target", "parse", "resolve", "assign"]

_PATH = re.compile(r"^(?P<table>[A-Za-z_][A-Za-z0-9_]*)(?:\[(?P<sel>[^\]]+)\])?(?:\.(?P<key>[A-Za-z_][A-Za-z0-9_]*))?$")
#: The field that names an item of each array of tables, when it has no ``name``.
_ITEM_NAME = {"drag": "gear"}


class PathError(ValueError):
    """A field path the case schema does not know (the message says why)."""


@dataclass(frozen=True)
class Target:
    """One concrete field: ``table`` (the table kind), ``index`` (the item of an
    array of tables, None for a single table or the whole array) and ``key``
    (None: the whole table or array)."""

    table: str
    index: int | None
    key: str | None

    def __str__(self) -> str:
        sel = f"[{self.index}]" if self.index is not None else ""
        return f"{self.table}{sel}" + (f".{self.key}" if self.key else "")


def parse(path: str) -> tuple[str, str | None, str | None]:
    """(table, selector, key) of ``path`` after checking table and key against the
    case schema; PathError otherwise."""
    if not isinstance(path, str):
        raise PathError(f"a field path must be a string, got {path!r}")
    m = _PATH.match(path.strip())
    if not m:
        raise PathError(f"{path!r} is not a field path (write table.key, array[name].key, array[*].key "
                        "or array[index].key)")
    table, sel, key = m.group("table"), m.group("sel"), m.group("key")
    s = schema()
    if table not in s["arrays"] and table not in s["tables"]:
        raise PathError(f"unknown table {table!r} in {path!r} (tables: {', '.join(s['tables'] + s['arrays'])})")
    if sel is not None and table not in s["arrays"]:
        raise PathError(f"[{table}] is a single table: write {table}.key, not {table}[...]")
    if key is not None and key not in s["keys"][table]:
        raise PathError(f"{table} has no key {key!r} (keys: {', '.join(s['keys'][table])})")
    if table in s["arrays"] and sel is None and key is not None:
        raise PathError(f"[[{table}]] is an array of tables: say which item, {table}[name].{key} or "
                        f"{table}[*].{key}")
    return table, sel, key


def resolve(path: str, data: dict) -> list[Target]:
    """The fields ``path`` sets in the case data ``data`` (parsed TOML)."""
    table, sel, key = parse(path)
    if sel is None:
        return [Target(table, None, key)]
    items = data.get(table, [])
    if not isinstance(items, list):
        raise PathError(f"the base case's {table} is not an array of tables")
    if sel.strip() == "*":
        if not items:
            raise PathError(f"{path!r}: the base case has no [[{table}]] item")
        return [Target(table, i, key) for i in range(len(items))]
    sel = sel.strip()
    if sel.isdigit():
        i = int(sel)
        if i >= len(items):
            raise PathError(f"{path!r}: the base case has {len(items)} [[{table}]] items (index from 0)")
        return [Target(table, i, key)]
    name_key = _ITEM_NAME.get(table, "name")
    found = [i for i, item in enumerate(items) if isinstance(item, dict) and item.get(name_key) == sel]
    if not found:
        names = [str(item.get(name_key)) for item in items if isinstance(item, dict)]
        raise PathError(f"{path!r}: no [[{table}]] item has {name_key} = {sel!r} "
                        f"(the base case has: {', '.join(names) or 'none'})")
    return [Target(table, i, key) for i in found]


def assign(data: dict, target: Target, value) -> None:
    """Write ``value`` (a deep copy) at ``target`` in ``data``, in place."""
    value = copy.deepcopy(value)
    if target.index is None:
        if target.key is None:
            data[target.table] = value
        else:
            data.setdefault(target.table, {})[target.key] = value
        return
    item = data[target.table][target.index]
    if target.key is None:
        data[target.table][target.index] = value
    else:
        item[target.key] = value


def overlaps(a: Target, b: Target) -> bool:
    """True if setting ``a`` and ``b`` would write the same field (one of them
    containing the other counts: a whole table and one of its keys)."""
    if a.table != b.table:
        return False
    if a.index is not None and b.index is not None and a.index != b.index:
        return False
    return a.key is None or b.key is None or a.key == b.key
