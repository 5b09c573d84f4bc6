"""docs/case-format.md cannot drift from the loader: its field tables are the ones
``python -m flexgear.model.case_fields`` generates from ``flexgear.model.case.schema()``;
every key the loader accepts is documented and every documented key is accepted;
every key of every shipped case is documented; its list of shipped examples is
cases/*.toml."""
from __future__ import annotations

import math
import re
import tomllib
from pathlib import Path

import pytest

from flexgear.model import case_fields
from flexgear.model.case import schema
from flexgear.model.case_fields import NESTED, UNDOCUMENTED, regenerate, render, unit_of

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "case-format.md"
CASES = sorted(p for p in (ROOT / "cases").glob("*.toml") if not p.name.endswith("_study.toml"))  # studies: tests/study
SUBTABLE_LINES = {"`[gear.bushing]`": "bushing", "`[mesh.impact]`": "impact"}


def _text() -> str:
    return DOC.read_text(encoding="utf-8")


def documented_rows() -> dict[tuple[str, str], str]:
    """(table kind, key) -> row, read from the "## Tables" section by its headings
    (independently of the generator's region markers)."""
    rows: dict[tuple[str, str], str] = {}
    section, kind = None, None
    for line in _text().splitlines():
        if line.startswith("## "):
            section, kind = line[3:].strip(), None
            continue
        if section != "Tables":
            continue
        heading = re.match(r"### `\[\[?(\w+)\]\]?`", line)
        if heading:
            kind = heading.group(1)
        for marker, sub in SUBTABLE_LINES.items():
            if line.startswith(marker):
                kind = sub
        row = re.match(r"\| `([^`]+)` \|", line)
        if row and kind:
            k, key = kind, row.group(1)
            if "[i]." in key:
                parent, key = key.split("[i].", 1)
                k = NESTED[(kind, parent)]
            assert (k, key) not in rows, f"{k}.{key} documented twice"
            rows[(k, key)] = line
    return rows


def accepted() -> set[tuple[str, str]]:
    return {(kind, key) for kind, keys in schema()["keys"].items() for key in keys}


def _case_keys(kind: str, table: dict):
    for key, value in table.items():
        yield kind, key
        sub = NESTED.get((kind, key))
        if sub is None:
            continue
        for item in value if isinstance(value, list) else [value]:
            if isinstance(item, dict):
                yield from _case_keys(sub, item)


# ============================================================================ generated, up to date
def test_field_tables_are_generated_and_up_to_date():
    text = _text()
    assert text.count("<!-- fields:begin ") >= len(schema()["keys"]) - 1  # sections[i] sits in shaft's
    assert regenerate(text) == text, "run: python -m flexgear.model.case_fields"
    assert case_fields.main([str(DOC), "--check"]) == 0


def test_every_accepted_key_is_documented():
    missing = sorted(accepted() - set(documented_rows()))
    assert not missing, f"accepted by the loader, not in docs/case-format.md: {missing}"


def test_every_documented_key_is_accepted():
    unknown = sorted(set(documented_rows()) - accepted())
    assert not unknown, f"in docs/case-format.md, refused by the loader: {unknown}"


def test_every_row_is_described():
    bare = [row for row in documented_rows().values() if UNDOCUMENTED in row]
    assert not bare, "describe these keys in docs/case-format.md:\n" + "\n".join(bare)


def test_unit_column_is_the_key_suffix():
    for (kind, key), row in documented_rows().items():
        unit = row.split(" | ")[1 if kind in ("bushing", "impact") else 2]
        assert (unit_of(key) or "–") in unit, (kind, key, unit)


@pytest.mark.parametrize("path", CASES, ids=[p.name for p in CASES])
def test_every_key_of_a_shipped_case_is_documented(path):
    data = tomllib.loads(path.read_text(encoding="utf-8"))
    rows = documented_rows()
    used = set()
    for name, value in data.items():
        for item in value if isinstance(value, list) else [value]:
            used |= set(_case_keys(name, item))
    missing = sorted(used - set(rows))
    assert not missing, f"{path.name} uses keys docs/case-format.md does not describe: {missing}"


def test_shipped_examples_listed_are_the_files_in_cases():
    listed = re.findall(r"^- `cases/([\w\-]+\.toml)`", _text(), flags=re.M)
    assert sorted(listed) == sorted(p.name for p in CASES)
    assert len(listed) == len(set(listed))


def test_top_level_headings_say_array_or_table():
    s, text = schema(), _text()
    for name in s["arrays"]:
        assert f"### `[[{name}]]`" in text, name
    for name in s["tables"]:
        assert f"### `[{name}]`" in text, name


def test_every_kind_is_top_level_or_nested():
    s = schema()
    top = set(s["arrays"]) | set(s["tables"])
    assert set(s["keys"]) == top | set(NESTED.values())
    for (parent, key), sub in NESTED.items():
        assert key in s["keys"][parent] and sub in s["keys"]


# ============================================================================ units
_FACTORS = {"1": 1.0, "10⁻³": 1e-3, "10⁻⁶": 1e-6, "10³": 1e3, "10⁶": 1e6, "10⁹": 1e9, "π/180": math.pi / 180,
            "2π/60": 2 * math.pi / 60, "1000^e": 1.0}  # N/mm^e: the reader applies 1000^e


def test_unit_table_matches_the_loader():
    units = schema()["units"]
    text = _text()
    for suffix, (factor, unit) in units.items():
        assert f"| `{suffix}` | {unit} |" in text, suffix
        written = case_fields._SI[suffix][0]
        assert math.isclose(_FACTORS[written], factor, rel_tol=1e-12), suffix


def test_every_unit_suffix_is_used_by_a_key():
    keys = [key for keys in schema()["keys"].values() for key in keys]
    for suffix in {**schema()["units"], **case_fields._EXTRA_UNITS}:
        assert any(unit_of(k) == unit_of("x" + suffix) and k.endswith(suffix) for k in keys), suffix


# ============================================================================ the generator itself
def test_a_new_key_gets_a_row_and_a_gone_key_loses_it(monkeypatch):
    rows = render("load")
    assert [r.split(" | ")[0] for r in rows[2:]] == [f"| `{k}`" for k in schema()["keys"]["load"]]
    assert all(UNDOCUMENTED in r for r in rows[2:])
    old = ["| key | type | unit | default | meaning / rule |", "| --- | --- | --- | --- | --- |",
           "| `torque_Nm` | number | N·m | required | resisting torque; plausible 1 … 2 |",
           "| `gone_key_s` | number | s | 0 | no longer read |"]
    new = render("load", old)
    assert not any("gone_key_s" in r for r in new)
    torque = next(r for r in new if r.startswith("| `torque_Nm`"))
    assert torque == "| `torque_Nm` | number | N·m | required | resisting torque; plausible -1e+06 … 1e+06 |"


def test_a_missing_region_is_an_error():
    text = _text()
    start = text.index("<!-- fields:begin vehicle -->")
    end = text.index("<!-- fields:end -->", start) + len("<!-- fields:end -->")
    with pytest.raises(ValueError, match="vehicle"):
        regenerate(text[:start] + text[end:])
