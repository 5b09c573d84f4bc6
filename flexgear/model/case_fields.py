"""The field tables of docs/case-format.md, written from the loader's own key lists.

    python -m flexgear.model.case_fields            # rewrite the marked regions of docs/case-format.md
    python -m flexgear.model.case_fields --check    # exit 1 (and say which) if one is out of date
    python -m flexgear.model.case_fields --print    # the generated tables on stdout

The document marks each generated table: ``<!-- fields:begin KIND -->`` …
``<!-- fields:end -->`` around the table of one kind of table (``gear``, ``mesh``,
``bushing`` …; ``shaft`` also holds ``sections[i].*``), ``<!-- units:begin -->`` …
``<!-- units:end -->`` around the unit suffixes. From the loader
(:func:`flexgear.model.case.schema`) come: which rows exist and in which order (the
keys each table accepts), the unit column (the key's suffix) and the
``plausible lo … hi`` at the end of each rule (``PLAUSIBLE``). The hand-written
cells — type, default, meaning / rule — are kept from the document as they are; a
key the loader accepts and the document does not describe yet gets a row that says
so (:data:`UNDOCUMENTED`, refused by tests/test_docs_case_format.py), and a row of a
key the loader no longer accepts is dropped. Everything outside the regions is left
alone.
"""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

from flexgear.model.case import plausible_text, schema

__all__ = ["DOC", "NESTED", "UNDOCUMENTED", "render", "regenerate", "documented_keys", "unit_of", "main"]

DOC = Path(__file__).resolve().parents[2] / "docs" / "case-format.md"

#: (table kind, key) -> the kind of the table(s) under that key
NESTED: dict[tuple[str, str], str] = {
    ("shaft", "sections"): "shaft_section",
    ("gear", "bushing"): "bushing",
    ("mesh", "impact"): "impact",
    ("housing", "mount"): "housing_mount",
}
#: sub-tables documented in their own short table: key | unit | default | rule
_SHORT = ("bushing", "impact")
#: a unit suffix the loader converts in the reader of its one key (µm → m)
_EXTRA_UNITS: dict[str, tuple[float, str]] = {"_um": (1e-6, "µm")}
#: the SI side of every suffix: (factor as written, SI unit); a suffix new to the loader
#: and missing here stops the generation (KeyError) instead of going undocumented
_SI: dict[str, tuple[str, str]] = {
    "_mm": ("10⁻³", "m"),
    "_um": ("10⁻⁶", "m"),
    "_deg": ("π/180", "rad"),
    "_GPa": ("10⁹", "Pa"),
    "_MPa": ("10⁶", "Pa"),
    "_kg_m3": ("1", "kg/m³"),
    "_kg": ("1", "kg"),
    "_kg_m2": ("1", "kg·m²"),
    "_N_per_m": ("1", "N/m"),
    "_Nm_per_rad": ("1", "N·m/rad"),
    "_N_s_per_m": ("1", "N·s/m"),
    "_Nm_s_per_rad": ("1", "N·m·s/rad"),
    "_N_s_per_mm": ("10³", "N·s/m"),
    "_rpm": ("2π/60", "rad/s"),
    "_rad_s": ("1", "rad/s"),
    "_rad_s2": ("1", "rad/s²"),
    "_Nm": ("1", "N·m"),
    "_s": ("1", "s"),
    "_hz": ("1", "Hz"),
    "_N_per_mm_e": ("1000^e", "N/m^e (e = the IMPACT exponent)"),
}
UNDOCUMENTED = "(not documented yet: describe it in docs/case-format.md)"

_BEGIN = re.compile(r"^(?P<indent>\s*)<!-- (?P<what>fields|units):begin ?(?P<kind>\w*) -->\s*$")
_END = re.compile(r"^\s*<!-- (?P<what>fields|units):end -->\s*$")
_PLAUSIBLE_TAIL = re.compile(r"(?:;\s*)?plausible \S+ … \S+\s*$")
_CELL_SPLIT = re.compile(r"(?<!\\)\|")


# ============================================================================ the loader's lists
def _units() -> dict[str, tuple[float, str]]:
    return {**schema()["units"], **_EXTRA_UNITS}


def unit_of(key: str) -> str:
    """The unit of ``key`` as the loader reads it (longest matching suffix), ``""``
    for a dimensionless key."""
    units = _units()
    best = max((s for s in units if key.endswith(s)), key=len, default="")
    return units[best][1] if best else ""


def rows_of(kind: str) -> list[tuple[str, str, str]]:
    """(kind of the key, key, key as written in the document) of a region, in the
    loader's order; the nested array of tables ``sections`` of a shaft follows it as
    ``sections[i].<key>``."""
    keys = schema()["keys"]
    out = []
    for key in keys[kind]:
        out.append((kind, key, key))
        sub = NESTED.get((kind, key))
        if sub is not None and sub not in _SHORT:
            out.extend((sub, k, f"{key}[i].{k}") for k in keys[sub])
    return out


# ============================================================================ rendering
def _cells(line: str) -> list[str]:
    inner = line.strip()
    if inner.startswith("|"):
        inner = inner[1:]
    if inner.endswith("|") and not inner.endswith("\\|"):
        inner = inner[:-1]
    return [c.strip() for c in _CELL_SPLIT.split(inner)]


def _row(cells) -> str:
    return "|" + "|".join(f" {c} " if c else " " for c in cells) + "|"


def _columns(kind: str) -> tuple[str, ...]:
    return ("key", "unit", "default", "rule") if kind in _SHORT else ("key", "type", "unit", "default",
                                                                      "meaning / rule")


def _old_rows(lines: list[str], kind: str) -> dict[str, dict[str, str]]:
    """The hand-written cells of a region's current rows, by the key as written."""
    cols = _columns(kind)
    rows = {}
    for line in lines:
        m = re.match(r"\s*\| `([^`]+)` \|", line)
        if not m:
            continue
        cells = _cells(line)
        rows[m.group(1)] = dict(zip(cols, cells + [""] * (len(cols) - len(cells))))
    return rows


def _unit_cell(key: str, old: str | None) -> str:
    unit = unit_of(key)
    if not unit:
        return old if old and old not in ("", "?") and not any(ch.isalpha() for ch in old) else "–"
    if old and unit in [u.strip() for u in old.split(",")]:
        return old  # e.g. "s, rpm" for [time_s, rpm] pairs
    return unit


def _rule_cell(kind: str, key: str, old: str | None) -> str:
    text = _PLAUSIBLE_TAIL.sub("", old if old is not None else UNDOCUMENTED).rstrip()
    if (kind, key) in schema()["plausible"]:
        text = f"{text}; {plausible_text(kind, key)}" if text else plausible_text(kind, key)
    return text


def render(kind: str, old_lines: list[str] = ()) -> list[str]:
    """The markdown table of ``kind``, hand-written cells taken from ``old_lines``."""
    if kind not in schema()["keys"]:
        raise KeyError(f"the loader has no table kind {kind!r}")
    cols = _columns(kind)
    old = _old_rows(list(old_lines), kind)
    out = [_row(cols), _row("---" for _ in cols)]
    for k, key, written in rows_of(kind):
        prev = old.get(written)
        cells = {c: prev[c] if prev else UNDOCUMENTED for c in cols}
        cells["key"] = f"`{written}`"
        cells["unit"] = _unit_cell(key, prev["unit"] if prev else None)
        cells[cols[-1]] = _rule_cell(k, key, prev[cols[-1]] if prev else None)
        out.append(_row(cells[c] for c in cols))
    return out


def render_units() -> list[str]:
    """The table of unit suffixes: suffix | unit | to SI."""
    order = list(_SI)
    out = ["| suffix | unit | to SI |", "| --- | --- | --- |"]
    for suffix in sorted(_units(), key=lambda sfx: (order.index(sfx) if sfx in order else len(order), sfx)):
        factor, si = _SI[suffix]
        to_si = "already SI" if factor == "1" else f"× {factor} → {si}"
        out.append(f"| `{suffix}` | {_units()[suffix][1]} | {to_si} |")
    return out


# ============================================================================ the document
def _regions(lines: list[str]):
    """(begin line, end line, "fields" | "units", kind, indent) of every marked region."""
    i = 0
    while i < len(lines):
        m = _BEGIN.match(lines[i])
        if not m:
            i += 1
            continue
        j = i + 1
        while j < len(lines) and not _END.match(lines[j]):
            if _BEGIN.match(lines[j]):
                raise ValueError(f"line {j + 1}: a region begins inside the region of line {i + 1}")
            j += 1
        if j == len(lines) or _END.match(lines[j]).group("what") != m.group("what"):
            raise ValueError(f"line {i + 1}: {m.group('what')} region without its end marker")
        yield i, j, m.group("what"), m.group("kind"), m.group("indent")
        i = j + 1


def _body(lines: list[str], i: int, j: int, what: str, kind: str, indent: str) -> list[str]:
    body = render(kind, lines[i + 1:j]) if what == "fields" else render_units()
    return ["", *(indent + row for row in body), ""]  # blank lines: the table renders as its own block


def regenerate(text: str) -> str:
    """``text`` (docs/case-format.md) with every marked region rewritten."""
    lines = text.split("\n")
    out: list[str] = []
    seen: set[str] = set()
    pos = 0
    for i, j, what, kind, indent in _regions(lines):
        out.extend(lines[pos:i + 1])
        out.extend(_body(lines, i, j, what, kind, indent))
        out.append(lines[j])
        pos = j + 1
        seen.add(kind if what == "fields" else "<units>")
    out.extend(lines[pos:])
    missing = sorted(k for k in schema()["keys"] if k not in seen and not _inline(k))
    if "<units>" not in seen:
        missing.append("<!-- units:begin --> (the unit suffixes)")
    if missing:
        raise ValueError(f"no marked region for: {', '.join(missing)}")
    return "\n".join(out)


def _inline(kind: str) -> bool:
    """A kind written inside its parent's region (``sections[i].*``)."""
    return any(sub == kind and sub not in _SHORT for sub in NESTED.values())


def documented_keys(text: str) -> dict[tuple[str, str], str]:
    """(table kind, key) -> its row, for every row inside a fields region."""
    rows: dict[tuple[str, str], str] = {}
    kind = None
    for line in text.split("\n"):
        m = _BEGIN.match(line)
        if m:
            kind = m.group("kind") if m.group("what") == "fields" else None
            continue
        if _END.match(line):
            kind = None
            continue
        row = re.match(r"\s*\| `([^`]+)` \|", line)
        if row and kind:
            written = row.group(1)
            k, key = kind, written
            if "[i]." in written:
                parent, key = written.split("[i].", 1)
                k = NESTED[(kind, parent)]
            rows[(k, key)] = line
    return rows


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m flexgear.model.case_fields", description=__doc__.split("\n")[0])
    p.add_argument("doc", nargs="?", type=Path, default=DOC, help="the case-format document (default: %(default)s)")
    g = p.add_mutually_exclusive_group()
    g.add_argument("--check", action="store_true", help="exit 1 if the document's tables are not up to date")
    g.add_argument("--print", action="store_true", help="print the generated tables (markdown), change nothing")
    args = p.parse_args(argv)
    text = args.doc.read_text(encoding="utf-8")
    new = regenerate(text)
    if args.print:
        lines = text.split("\n")
        for i, j, what, kind, _ in _regions(lines):
            print(f"### {kind or 'unit suffixes'}")
            print("\n".join(_body(lines, i, j, what, kind, "")))
        return 0
    if new == text:
        return 0
    if args.check:
        print(f"{args.doc}: field tables out of date; run python -m flexgear.model.case_fields", file=sys.stderr)
        return 1
    args.doc.write_text(new, encoding="utf-8")
    print(f"{args.doc}: field tables rewritten")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
