"""docs/case-format.md lists every plausibility range of the loader beside its field,
with the same numbers as ``flexgear.model.case.PLAUSIBLE``; the shipped cases lie
inside every range (they are real gearboxes)."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

from flexgear.errors import CaseError
from flexgear.model.case import PLAUSIBLE, loads_case, plausible_text
from flexgear.model.case_fields import NESTED

ROOT = Path(__file__).resolve().parents[2]
DOC = ROOT / "docs" / "case-format.md"
SUBTABLES = {"`[gear.bushing]`": "bushing", "`[mesh.impact]`": "impact"}


def documented_rows() -> dict[tuple[str, str], str]:
    """(table kind, key) -> the row's text, from the tables of docs/case-format.md."""
    rows, kind = {}, None
    for line in DOC.read_text(encoding="utf-8").splitlines():
        heading = re.match(r"### `\[\[?(\w+)\]\]?`", line)
        if heading:
            kind = heading.group(1)
        for marker, sub in SUBTABLES.items():
            if line.startswith(marker):
                kind = sub
        row = re.match(r"\| `([\w\[\].]+)` \|", line)
        if row and kind:
            key, k = row.group(1), kind
            if "[i]." in key:  # a nested array of tables: sections[i].x of a shaft, mount[i].x of the housing
                parent, key = key.split("[i].", 1)
                k = NESTED[(kind, parent)]
            rows[(k, key)] = line
    return rows


@pytest.mark.parametrize("kind, key", sorted(PLAUSIBLE))
def test_documented_beside_its_field(kind, key):
    rows = documented_rows()
    assert (kind, key) in rows, f"docs/case-format.md has no row for {kind}.{key}"
    assert plausible_text(kind, key) in rows[(kind, key)]


@pytest.mark.parametrize("kind, key", sorted(PLAUSIBLE))
def test_edges_are_accepted_and_beyond_refused(kind, key):
    """A (kind, key) range refuses a value 10 % beyond either edge and names the field."""
    lo, hi = PLAUSIBLE[(kind, key)]
    from flexgear.model.case import _Loader  # the range check itself, without a whole case
    loader = _Loader("x.toml")
    loader.plausible("f", kind, key, lo)
    loader.plausible("f", kind, key, hi)
    for beyond in (hi * 1.1 + 1e-300, lo - 0.1 * abs(lo) - 1e-3):
        with pytest.raises(CaseError) as info:
            loader.plausible("f", kind, key, beyond)
        assert info.value.field == "f" and "plausible range" in info.value.reason


def test_shipped_cases_load():
    for path in sorted(p for p in (ROOT / "cases").glob("*.toml") if not p.name.endswith("_study.toml")):
        loads_case(path.read_text(encoding="utf-8"), str(path))
