"""Case fields addressed by path, for parameter studies (docs/study-format.md).

A path names one field, or several, of a case file's TOML data:

    engine.mean_speed_rpm         the key of a single table ([engine], [load], [solver], ...)
    mesh[first].backlash_mm       the key of the [[mesh]] item whose name is "first"
    drag[fifth_wheel].constant_Nm an item without a name by its gear ([[drag]])
    mesh[*].backlash_mm           that key of every [[mesh]] item
    mesh[2].backlash_mm           by position (from 0)
    shaft[input].sections[0].inner_d_mm   a key of a nested table (an array of them by
                                  position: ``sections[i]``; a single one: ``gear[g].bushing.radial_stiffness_N_per_m``)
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

_PATH = re.compile(r"^(?P<table>[A-Za-z_][A-Za-z0-9_]*)(?:\[(?P<sel>[^\]]+)\])?(?:\.(?P<key>[A-Za-z_][A-Za-z0-9_]*))?"
                   r"(?:\[(?P<sub_index>[0-9]+)\])?(?:\.(?P<sub_key>[A-Za-z_][A-Za-z0-9_]*))?$")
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
    sub_index: int | None = None  # the item of a nested array of tables (``sections[i]``)
    sub_key: str | None = None    # the key in the nested table

    def __str__(self) -> str:
        sel = f"[{self.index}]" if self.index is not None else ""
        sub = (f"[{self.sub_index}]" if self.sub_index is not None else "") + \
            (f".{self.sub_key}" if self.sub_key else "")
        return f"{self.table}{sel}" + (f".{self.key}" if self.key else "") + sub


def parse(path: str) -> tuple[str, str | None, str | None]:
    """(table, selector, key) of ``path`` after checking table and key (and a nested
    table's index and key, :func:`parse_nested`) against the case schema; PathError
    otherwise."""
    table, sel, key, _, _ = parse_nested(path)
    return table, sel, key


def parse_nested(path: str) -> tuple[str, str | None, str | None, int | None, str | None]:
    """(table, selector, key, nested index, nested key) of ``path`` (see :func:`parse`)."""
    if not isinstance(path, str):
        raise PathError(f"a field path must be a string, got {path!r}")
    m = _PATH.match(path.strip())
    if not m:
        raise PathError(f"{path!r} is not a field path (write table.key, array[name].key, array[*].key "
                        "or array[index].key)")
    table, sel, key = m.group("table"), m.group("sel"), m.group("key")
    sub_index = int(m.group("sub_index")) if m.group("sub_index") is not None else None
    sub_key = m.group("sub_key")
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
    if sub_index is not None or sub_key is not None:
        from flexgear.model.case_fields import NESTED
        kind = NESTED.get((table, key))
        if kind is None:
            raise PathError(f"{table}.{key} holds no nested table (nested: "
                            f"{', '.join(f'{t}.{k}' for t, k in NESTED)})")
        if sub_key is not None and sub_key not in s["keys"][kind]:
            raise PathError(f"{table}.{key} has no key {sub_key!r} (keys: {', '.join(s['keys'][kind])})")
    return table, sel, key, sub_index, sub_key


def resolve(path: str, data: dict) -> list[Target]:
    """The fields ``path`` sets in the case data ``data`` (parsed TOML)."""
    table, sel, key, sub_index, sub_key = parse_nested(path)
    out = _resolve_item(path, data, table, sel, key)
    if sub_index is None and sub_key is None:
        return out
    nested = []
    for t in out:
        holder = data.get(t.table) if t.index is None else data[t.table][t.index]
        value = holder.get(t.key) if isinstance(holder, dict) else None
        if sub_index is not None:
            if not isinstance(value, list) or sub_index >= len(value):
                n = len(value) if isinstance(value, list) else 0
                raise PathError(f"{path!r}: {t} has {n} nested tables (index from 0)")
        elif not isinstance(value, dict):
            raise PathError(f"{path!r}: {t} is not a table in the base case")
        nested.append(Target(t.table, t.index, t.key, sub_index, sub_key))
    return nested


def _resolve_item(path: str, data: dict, table: str, sel, key) -> list[Target]:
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
    if target.sub_index is not None or target.sub_key is not None:
        holder = data[target.table] if target.index is None else data[target.table][target.index]
        nested = holder[target.key]
        if target.sub_index is not None:
            if target.sub_key is None:
                nested[target.sub_index] = value
            else:
                nested[target.sub_index][target.sub_key] = value
        else:
            nested[target.sub_key] = value
        return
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
    if not (a.key is None or b.key is None or a.key == b.key):
        return False
    if a.key is None or b.key is None:
        return True
    if a.sub_index is not None and b.sub_index is not None and a.sub_index != b.sub_index:
        return False
    return a.sub_key is None or b.sub_key is None or a.sub_key == b.sub_key
