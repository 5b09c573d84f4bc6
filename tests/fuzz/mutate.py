"""Mutated copies of the shipped case files, for the loader's property test.

A mutant is a shipped case (parsed, edited as data, written back as TOML) or its
bytes edited directly: keys deleted, types flipped, NaN / inf / huge / negative /
zero numbers, broken references, duplicate names, odd names, deep nesting, unknown
keys, invalid TOML, binary bytes, a byte-order mark. The edits are drawn through a
:class:`Chooser`, so the same code runs under hypothesis (which shrinks a failing
mutant to its smallest edit) and with a plain seeded ``random.Random`` (``make
fuzz``).
"""
from __future__ import annotations

import copy
import math
import random
import tomllib
from pathlib import Path
from typing import Any, Protocol, Sequence

import tomli_w

from flexgear.model.case import PLAUSIBLE

CASES_DIR = Path(__file__).resolve().parents[2] / "cases"
SHIPPED = tuple(sorted(p for p in CASES_DIR.glob("*.toml") if not p.name.endswith("_study.toml")))


class Chooser(Protocol):
    def choice(self, options: Sequence[Any]) -> Any: ...
    def integer(self, lo: int, hi: int) -> int: ...


class RandomChooser:
    """A :class:`Chooser` on ``random.Random(seed)``."""

    def __init__(self, seed: int):
        self.rng = random.Random(seed)

    def choice(self, options):
        return options[self.rng.randrange(len(options))]

    def integer(self, lo, hi):
        return self.rng.randint(lo, hi)


class HypothesisChooser:
    """A :class:`Chooser` on hypothesis' ``st.data()`` draws."""

    def __init__(self, data):
        from hypothesis import strategies as st
        self.data, self.st = data, st

    def choice(self, options):
        return self.data.draw(self.st.sampled_from(list(options)))

    def integer(self, lo, hi):
        return self.data.draw(self.st.integers(lo, hi))


def shipped_data() -> dict[Path, dict]:
    return {p: tomllib.loads(p.read_text(encoding="utf-8")) for p in SHIPPED}


# --------------------------------------------------------------------------- paths
def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path (tuple of keys / indices) below ``node``, containers included."""
    out = []
    if isinstance(node, dict):
        for k, v in node.items():
            out.append(prefix + (k,))
            out += _paths(v, prefix + (k,))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.append(prefix + (i,))
            out += _paths(v, prefix + (i,))
    return out


def _parent(data: Any, path: tuple) -> Any:
    node = data
    for k in path[:-1]:
        node = node[k]
    return node


def _numbers(data: dict) -> list[tuple]:
    return [p for p in _paths(data)
            if isinstance(_parent(data, p)[p[-1]], (int, float)) and not isinstance(_parent(data, p)[p[-1]], bool)]


# --------------------------------------------------------------------------- values
HUGE_INT = 10 ** 400
NUMBERS = (math.nan, math.inf, -math.inf, 1e308, -1e308, 1.8e308 / 10, 1e300, 1e-300, -1e-300, 0, 0.0, -1,
           -1.0, 1, 1e12, 1e-12, HUGE_INT, -HUGE_INT, 2 ** 63, 5e-324)
FACTORS = (-1.0, 0.0, 1e-12, 1e-6, 1e-3, 0.1, 0.5, 0.99, 1.01, 2.0, 10.0, 1e3, 1e6, 1e12)
MILD_FACTORS = (0.2, 0.5, 0.8, 0.9, 0.99, 1.01, 1.1, 1.25, 2.0, 5.0)
ODD_NAMES = ("", " ", "a\n", "\n", "x y", "é", "../up", "a/b", "a.b", "-", "_", "0", "x" * 300, "NUL\x00",
             "tab\t", "名前", "a\r\n", "CON", ".", "..")
OTHER_VALUES = (  # drawn by deepcopy: a mutant must never change these
    "x", "", True, False, 0, 1.5, -2, [], [1, 2], ["a"], {}, {"a": 1}, [{"b": 2}],
                "2000-01-01", math.nan)


def _nested(depth: int) -> Any:
    v: Any = 1
    for i in range(depth):
        v = [v] if i % 2 else {"k": v}
    return v


# --------------------------------------------------------------------------- data edits
def _edit_delete(data, c: Chooser):
    paths = [p for p in _paths(data)]
    p = c.choice(paths)
    parent = _parent(data, p)
    del parent[p[-1]]


def _edit_type(data, c):
    p = c.choice(_paths(data))
    _parent(data, p)[p[-1]] = copy.deepcopy(c.choice(OTHER_VALUES))


def _edit_number(data, c):
    nums = _numbers(data)
    if not nums:
        return
    p = c.choice(nums)
    parent = _parent(data, p)
    if c.integer(0, 1):
        parent[p[-1]] = c.choice(NUMBERS)
    else:
        v = parent[p[-1]]
        parent[p[-1]] = type(v)(v * c.choice(FACTORS)) if isinstance(v, float) else int(v * c.choice((-1, 0, 2, 10, 1000)))


def _edit_reference(data, c):
    strings = [p for p in _paths(data) if isinstance(_parent(data, p)[p[-1]], str)]
    if not strings:
        return
    p = c.choice(strings)
    names = sorted({_parent(data, q)[q[-1]] for q in strings if q[-1] == "name"})
    _parent(data, p)[p[-1]] = c.choice(names + ["nonexistent", "neutral"])


def _edit_duplicate(data, c):
    arrays = [k for k, v in data.items() if isinstance(v, list) and v]
    if not arrays:
        return
    k = c.choice(arrays)
    data[k].insert(c.integer(0, len(data[k])), copy.deepcopy(c.choice(data[k])))


def _edit_name(data, c):
    names = [p for p in _paths(data) if p[-1] == "name" or (len(p) >= 2 and p[-2] in ("gears", "engaged"))]
    if not names:
        return
    p = c.choice(names)
    _parent(data, p)[p[-1]] = c.choice(ODD_NAMES)


def _edit_unknown_key(data, c):
    tables = [p for p in _paths(data) if isinstance(_parent(data, p)[p[-1]], dict)]
    target = data
    if tables and c.integer(0, 1):
        p = c.choice(tables)
        target = _parent(data, p)[p[-1]]
    target[c.choice(("", " ", "teth", "x", "name2", "é", "a.b", "\n"))] = copy.deepcopy(c.choice(OTHER_VALUES))


def _edit_nesting(data, c):
    p = c.choice(_paths(data))
    _parent(data, p)[p[-1]] = _nested(c.choice((1, 2, 5, 20, 50)))


def _edit_array(data, c):
    """An array of tables reduced to none, one or many items; or emptied."""
    arrays = [k for k, v in data.items() if isinstance(v, list)]
    if not arrays:
        return
    k = c.choice(arrays)
    data[k] = data[k][:c.integer(0, len(data[k]))]


DATA_EDITS = (_edit_delete, _edit_type, _edit_number, _edit_number, _edit_reference, _edit_duplicate,
              _edit_name, _edit_unknown_key, _edit_nesting, _edit_array)


# --------------------------------------------------------------------------- byte edits
def _bytes_edit(raw: bytes, c: Chooser) -> bytes:
    kind = c.integer(0, 7)
    pos = c.integer(0, len(raw))
    if kind == 0:  # a byte that is not UTF-8
        return raw[:pos] + bytes([c.choice((0xff, 0xfe, 0xc3, 0x80, 0x00))]) + raw[pos:]
    if kind == 1:  # byte-order mark
        return b"\xef\xbb\xbf" + raw
    if kind == 2:  # truncated
        return raw[:pos]
    if kind == 3:  # a line deleted or doubled
        lines = raw.split(b"\n")
        i = c.integer(0, len(lines) - 1)
        return b"\n".join(lines[:i] + ([lines[i]] * c.integer(0, 2)) + lines[i + 1:])
    if kind == 4:  # deep nesting in TOML text (the parser recurses)
        d = c.choice((100, 500, 1000, 5000))
        return raw + b"\n[case2]\nx = " + b"[" * d + b"]" * d + b"\n"
    if kind == 5:  # an integer that no float can hold
        return raw.replace(b"= 210", b"= 210" + b"0" * 400, 1) if b"= 210" in raw else raw + b"\nx = 1" + b"0" * 400
    if kind == 6:  # random binary
        return raw[:pos] + bytes(c.integer(0, 255) for _ in range(c.integer(1, 8))) + raw[pos:]
    return raw[:pos] + c.choice((b"\"", b"[", b"]", b"=", b"\n[[", b"'''", b"\\u")) + raw[pos:]


def mutant(c: Chooser, shipped: dict[Path, dict] | None = None) -> tuple[str, bytes]:
    """(description, bytes of a mutated case file)."""
    shipped = shipped or shipped_data()
    path = c.choice(list(shipped))
    data = copy.deepcopy(shipped[path])
    done = []
    if c.integer(0, 5) == 0:
        raw = tomli_w.dumps(data).encode("utf-8")
        done.append("bytes")
        return f"{path.name}: {done}", _bytes_edit(raw, c)
    for _ in range(c.integer(1, 3)):
        edit = c.choice(DATA_EDITS)
        edit(data, c)
        done.append(edit.__name__[6:])
    return f"{path.name}: {done}", _dump(data)


def mild_mutant(c: Chooser, shipped: dict[Path, dict] | None = None) -> tuple[str, bytes]:
    """A shipped case with one number scaled by a modest factor, or set to an extreme
    (most are accepted: the sample that exercises the builders)."""
    shipped = shipped or shipped_data()
    path = c.choice(list(shipped))
    data = copy.deepcopy(shipped[path])
    nums = _numbers(data)
    p = c.choice(nums)
    parent = _parent(data, p)
    v = parent[p[-1]]
    key = next((k for k in reversed(p) if isinstance(k, str)), "")
    ends = sorted({b for (_, k), r in PLAUSIBLE.items() if k == key for b in r})
    roll = c.integer(0, 3)
    if roll == 0:
        new = c.choice((0, 1, 1e-6, 1e6, 1e12, 1e-12, -1))
    elif roll == 1 and ends:  # the edge of what the loader accepts
        new = c.choice(ends)
    else:
        f = c.choice(MILD_FACTORS)
        new = int(round(v * f)) if isinstance(v, int) else v * f
    parent[p[-1]] = new
    return f"{path.name}: {'/'.join(map(str, p))} {v!r} -> {new!r}", _dump(data)


def _dump(data: dict) -> bytes:
    try:
        return tomli_w.dumps(data).encode("utf-8")
    except (TypeError, ValueError, RecursionError):  # a value TOML cannot hold (e.g. NUL in a key)
        return repr(data).encode("utf-8", "replace")
