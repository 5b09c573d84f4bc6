"""Study files: a base case, the model(s), times and axes -> the points to run
(docs/study-format.md).

    study = load_study("cases/six_speed_rattle_study.toml")
    points = study.points()          # every point resolved and validated, nothing run

A study is read and every one of its points is built into a validated
:class:`~flexgear.model.case.Case` before anything runs: a bad point raises
:class:`StudyError` naming the study file, the axis, the value and the case field
(``file: axis[speed_rpm] = 99999: engine.mean_speed_rpm: ... outside the plausible
range ...``).

Axes (``[[axis]]``, each with a ``name``):

``field`` + ``values``
    one case field (or several, by ``mesh[*]``) set to each value in turn
    (:mod:`flexgear.study.fieldpath`);
``variants``
    named variants, each a table of ``"path" = value`` setting several fields at
    once (``backlash = {max = {...}, nominal = {...}, min = {...}}``);
``engaged``
    the gear engaged from t = 0: a list of loose gears (or of lists of them; with
    ``labels``), each setting ``shift = [{time_s = 0.0, engaged = [...]}]``.

Points are the full factorial of the axes, except that the axes of one group in
``zip = [["a", "b"]]`` advance together (equal lengths). ``[set]`` holds fields set
at every point (applied first; an axis may not set the same field). A study with
several models runs every point with each.
"""
from __future__ import annotations

import copy
import difflib
import hashlib
import itertools
import json
import math
import numbers
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from flexgear.errors import CaseError
from flexgear.study import fieldpath
from flexgear.study.fieldpath import PathError, Target

__all__ = ["StudyError", "Axis", "Point", "Study", "load_study", "loads_study"]

_STUDY_KEYS = ("name", "description", "case", "models", "end_time_s", "settle_time_s", "zip")
_AXIS_KEYS = ("name", "field", "values", "variants", "engaged", "labels")
_REPORT_KEYS = ("x", "lines", "panels", "metric", "spectra", "housing_x", "housing_lines")
#: The fields whose axes the housing-noise figure takes by default for its x and its
#: lines (flexgear.study.housing_report): input speed, excitation level.
HOUSING_X_FIELD = "engine.mean_speed_rpm"
HOUSING_LINES_FIELD = "engine.acceleration_amplitude_rad_s2"
_TOP = ("study", "set", "axis", "report", "fatigue")
#: The rattle metric the figures draw by default (study.table columns).
DEFAULT_METRIC = "mean_impulse_Ns"


class StudyError(CaseError):
    """A study file is malformed, or one of its points is not a valid case:
    ``file: field: reason`` like :class:`~flexgear.errors.CaseError`."""


@dataclass(frozen=True)
class Axis:
    """One axis: ``labels`` (what the table shows: the value, or the variant's
    name) and, per label, the (path, value) pairs it sets."""

    name: str
    labels: tuple
    settings: tuple  # per label: tuple of (path, value)

    def __len__(self) -> int:
        return len(self.labels)


@dataclass(frozen=True)
class Point:
    """One resolved point: its position ``index``, the axis labels ``labels``
    (axis name -> label), the ``model``, the changed case data ``case_data`` (parsed
    TOML, the case file's units) and its ``case`` (validated, SI). ``key`` is a hash
    of the resolved case data, the model, the times and the flexgear version: a
    finished point with the same key is not run again (``--resume``)."""

    index: int
    labels: dict
    model: str
    case_data: dict = field(repr=False)
    case: object = field(repr=False)
    key: str = ""


@dataclass(frozen=True)
class Study:
    """A loaded study (see module docstring). Times in s."""

    name: str
    description: str
    source: Path
    base_case: Path
    base_data: dict = field(repr=False)
    models: tuple[str, ...] = ("torsional",)
    end_time: float | None = None
    settle_time: float = 0.0
    fixed: tuple = ()          # (path, value) set at every point
    axes: tuple[Axis, ...] = ()
    zip_groups: tuple[tuple[str, ...], ...] = ()
    report: dict = field(default_factory=dict)
    fatigue: dict | None = None   # the [fatigue] table with defaults (flexgear.study.fatigue)

    def axis_names(self) -> list[str]:
        return [a.name for a in self.axes]

    def combinations(self) -> list[dict]:
        """axis name -> label index, for every point (models not included)."""
        groups = []
        grouped = {n for g in self.zip_groups for n in g}
        by_name = {a.name: a for a in self.axes}
        for a in self.axes:
            if a.name not in grouped:
                groups.append((a.name,))
            elif any(a.name == g[0] for g in self.zip_groups):
                groups.append(next(g for g in self.zip_groups if g[0] == a.name))
        ranges = [range(len(by_name[g[0]])) for g in groups]
        out = []
        for combo in itertools.product(*ranges):
            out.append({name: i for g, i in zip(groups, combo) for name in g})
        return out

    def points(self) -> list[Point]:
        """Every point, resolved and validated (StudyError for the first bad one)."""
        from flexgear import __version__
        from flexgear.model.case import case_from_data
        by_name = {a.name: a for a in self.axes}
        base = copy.deepcopy(self.base_data)
        fixed_targets = self._apply(base, self.fixed, "set")
        points = []
        for combo in self.combinations():
            data = copy.deepcopy(base)
            seen: list[tuple[Target, str]] = [(t, "set") for t in fixed_targets]
            labels = {}
            for name, i in combo.items():
                axis = by_name[name]
                labels[name] = axis.labels[i]
                where = f"axis[{name}] = {_show(axis.labels[i])}"
                targets = self._apply(data, axis.settings[i], where)
                for t in targets:
                    for other, owner in seen:
                        if fieldpath.overlaps(t, other) and owner != where:
                            raise StudyError(self.source, where,
                                             f"sets {t}, which {owner} sets too: two axes may not set one field")
                    seen.append((t, where))
            where = ", ".join(f"{n} = {_show(v)}" for n, v in labels.items()) or "the base case"
            try:
                case = case_from_data(data, source=f"{self.source} [point {where}]")
            except CaseError as err:
                culprit = _culprit(err.field, seen)
                head = f"{culprit}, at the point {where}" if culprit else f"point {where}"
                raise StudyError(self.source, head, f"{err.field}: {err.reason} (case {self.base_case})") from None
            self._check_times(case, where)
            def fail(f, reason, where=where):
                raise StudyError(self.source, f, f"{reason} (point {where})")
            if self.fatigue is not None:
                from flexgear.study.fatigue import check_point
                check_point(case, self.fatigue, self.models, fail)
            if self.report.get("spectra"):
                from flexgear.study.spectra import check_channels
                check_channels(case, self.report["spectra"], fail)
            for model in self.models:
                self._check_model(case, model, where)
                key = _point_key(data, model, self.end_time, self.settle_time, __version__, self.fatigue,
                                 self.report.get("spectra"))
                points.append(Point(index=len(points), labels=dict(labels), model=model, case_data=data,
                                    case=case, key=key))
        return points

    def _apply(self, data: dict, settings, where: str) -> list[Target]:
        targets = []
        for path, value in settings:
            try:
                found = fieldpath.resolve(path, data)
            except PathError as err:
                raise StudyError(self.source, where, str(err)) from None
            for t in found:
                if any(fieldpath.overlaps(t, other) for other in targets):
                    raise StudyError(self.source, where, f"sets {t} twice")
                fieldpath.assign(data, t, value)
            targets.extend(found)
        return targets

    def _check_times(self, case, where: str) -> None:
        end = self.end_time if self.end_time is not None else case.solver.end_time
        if self.settle_time >= end:
            raise StudyError(self.source, "study.settle_time_s",
                             f"{self.settle_time:g} s is not before the end time {end:g} s (point {where})")

    def _check_model(self, case, model: str, where: str) -> None:
        from flexgear.builders.registry import get_builder
        try:
            get_builder(model).check(case)
        except CaseError as err:
            raise StudyError(self.source, f"point {where}", f"model {model}: {err.field}: {err.reason}") from None


# --------------------------------------------------------------------------- #
# reading
# --------------------------------------------------------------------------- #
def load_study(path: str | Path) -> Study:
    """Read a study file (TOML, docs/study-format.md); the base case path is
    relative to the study file. StudyError if anything is wrong; the points are
    validated by :meth:`Study.points`."""
    p = Path(path)
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise StudyError(p, "<file>", f"cannot read the study file ({getattr(exc, 'strerror', None) or exc})") \
            from None
    return loads_study(text, source=p)


def loads_study(text: str, source: str | Path = "<study>") -> Study:
    """Parse study text; ``source`` is its path (base case paths are relative to
    its folder)."""
    source = Path(source)
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise StudyError(source, "<toml>", f"not valid TOML: {exc}") from None
    _known(source, "", data, _TOP)
    st = data.get("study")
    if not isinstance(st, dict):
        raise StudyError(source, "study", "required table [study] is missing")
    _known(source, "study", st, _STUDY_KEYS)
    name = _string(source, "study.name", st.get("name", source.stem))
    case_rel = st.get("case")
    if not isinstance(case_rel, str) or not case_rel:
        raise StudyError(source, "study.case", "give the base case file, e.g. case = \"six_speed_transaxle.toml\"")
    base_case = (source.parent / case_rel) if not Path(case_rel).is_absolute() else Path(case_rel)
    try:
        base_data = tomllib.loads(base_case.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        raise StudyError(source, "study.case", f"cannot read the base case {base_case} "
                                               f"({getattr(exc, 'strerror', None) or exc})") from None
    except tomllib.TOMLDecodeError as exc:
        raise StudyError(source, "study.case", f"the base case {base_case} is not valid TOML: {exc}") from None
    models = _models(source, st.get("models", ["torsional"]))
    end = st.get("end_time_s")
    if end is not None:
        end = _time(source, "study.end_time_s", end, allow_zero=False)
    settle = _time(source, "study.settle_time_s", st.get("settle_time_s", 0.0), allow_zero=True)
    fixed = _settings(source, "set", data.get("set", {}))
    axes_raw = data.get("axis", [])
    if not isinstance(axes_raw, list) or not all(isinstance(a, dict) for a in axes_raw):
        raise StudyError(source, "axis", "write each axis as an [[axis]] table")
    axes = tuple(_axis(source, i, a, base_data) for i, a in enumerate(axes_raw))
    names = [a.name for a in axes]
    dup = {n for n in names if names.count(n) > 1}
    if dup:
        raise StudyError(source, "axis", f"axis names must differ: {', '.join(sorted(dup))} twice")
    fatigue = None
    if "fatigue" in data:
        from flexgear.study.fatigue import FATIGUE_KEYS, check_fatigue

        def fail(f, reason):
            raise StudyError(source, f, reason)
        if isinstance(data["fatigue"], dict):
            _known(source, "fatigue", data["fatigue"], FATIGUE_KEYS)
        fatigue = check_fatigue(data["fatigue"], fail)
    from flexgear.study.table import FATIGUE_COLUMNS, RESERVED
    bad = (set(RESERVED) | (set(FATIGUE_COLUMNS) if fatigue is not None else set())) & set(names)
    if bad:
        raise StudyError(source, "axis", f"{', '.join(sorted(bad))} names a table column; choose another axis name")
    zips = _zips(source, st.get("zip", []), {a.name: a for a in axes})
    report = _report(source, data.get("report", {}), axes)
    return Study(name=name, description=_string(source, "study.description", st.get("description", "")),
                 source=source, base_case=base_case, base_data=base_data, models=models, end_time=end,
                 settle_time=settle, fixed=fixed, axes=axes, zip_groups=zips, report=report, fatigue=fatigue)


def _known(source, where: str, table: dict, allowed) -> None:
    for key in table:
        if key not in allowed:
            close = difflib.get_close_matches(key, allowed, n=1, cutoff=0.6)
            hint = f"; did you mean {close[0]!r}?" if close else ""
            raise StudyError(source, f"{where}.{key}" if where else key,
                             f"unknown key{hint} (allowed: {', '.join(allowed)})")


def _string(source, where: str, value) -> str:
    if not isinstance(value, str):
        raise StudyError(source, where, f"must be a string, got {value!r}")
    return value


def _time(source, where: str, value, allow_zero: bool) -> float:
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value) \
            or value < 0 or (value == 0 and not allow_zero):
        raise StudyError(source, where, f"must be a time {'>= 0' if allow_zero else '> 0'} s, got {value!r}")
    return float(value)


def _models(source, value) -> tuple[str, ...]:
    from flexgear.builders.registry import BUILDERS
    if isinstance(value, str):
        value = [value]
    if not isinstance(value, list) or not value:
        raise StudyError(source, "study.models", f"must be a list of model names, got {value!r}")
    for m in value:
        if m not in BUILDERS:
            raise StudyError(source, "study.models", f"unknown model {m!r}; choose from {', '.join(BUILDERS)}")
    if len(set(value)) != len(value):
        raise StudyError(source, "study.models", "a model is listed twice")
    return tuple(value)


def _settings(source, where: str, table) -> tuple:
    """(path, value) pairs of a table of ``"path" = value`` (paths checked)."""
    if not isinstance(table, dict):
        raise StudyError(source, where, "must be a table of \"path\" = value")
    out = []
    for path, value in _flatten(table):
        try:
            fieldpath.parse(path)
        except PathError as err:
            raise StudyError(source, f"{where}.{path}", str(err)) from None
        out.append((path, value))
    return tuple(out)


def _flatten(table: dict, prefix: str = ""):
    """``(path, value)`` pairs of a settings table. TOML reads ``engine.mean_speed_rpm
    = 1`` (unquoted) as a nested table, so nested tables are merged key by key: a
    table value never replaces a whole table (a list of tables, e.g. ``shift``, is a
    value)."""
    for key, value in table.items():
        path = f"{prefix}.{key}" if prefix else key
        if isinstance(value, dict):
            yield from _flatten(value, path)
        else:
            yield path, value


def _axis(source, i: int, raw: dict, base_data: dict) -> Axis:
    name = raw.get("name")
    where = f"axis[{i}]" if not isinstance(name, str) else f"axis[{name}]"
    if not isinstance(name, str) or not name.isidentifier():
        raise StudyError(source, f"{where}.name", f"give each axis a name (letters, digits, _), got {name!r}")
    _known(source, where, raw, _AXIS_KEYS)
    kinds = [k for k in ("field", "variants", "engaged") if k in raw]
    if len(kinds) != 1:
        raise StudyError(source, where, "give exactly one of field (with values), variants or engaged")
    kind = kinds[0]
    if kind == "field":
        path = raw["field"]
        try:
            fieldpath.resolve(path, base_data)
        except PathError as err:
            raise StudyError(source, f"{where}.field", str(err)) from None
        values = raw.get("values")
        if not isinstance(values, list) or not values:
            raise StudyError(source, f"{where}.values", "give a non-empty list of values")
        if "labels" in raw:
            raise StudyError(source, f"{where}.labels", "a field axis is labelled by its values")
        _distinct(source, f"{where}.values", values)
        return Axis(name, tuple(values), tuple(((path, v),) for v in values))
    if "values" in raw:
        raise StudyError(source, f"{where}.values", f"values belong to a field axis, not to {kind}")
    if kind == "variants":
        variants = raw["variants"]
        if not isinstance(variants, dict) or not variants:
            raise StudyError(source, f"{where}.variants", "give a table of named variants, each a table of "
                                                          "\"path\" = value")
        if "labels" in raw:
            raise StudyError(source, f"{where}.labels", "variants are labelled by their names")
        labels, settings = [], []
        for label, table in variants.items():
            if not isinstance(table, dict) or not table:
                raise StudyError(source, f"{where}.variants.{label}", "must be a table of \"path\" = value")
            labels.append(label)
            settings.append(_settings(source, f"{where}.variants.{label}", table))
        return Axis(name, tuple(labels), tuple(settings))
    engaged = raw["engaged"]
    if not isinstance(engaged, list) or not engaged:
        raise StudyError(source, f"{where}.engaged", "give a list of loose gears (or of lists of them)")
    sets = [g if isinstance(g, list) else [g] for g in engaged]
    loose = {g.get("name") for g in base_data.get("gear", []) if isinstance(g, dict) and g.get("mount") == "loose"}
    for s in sets:
        for g in s:
            if g not in loose:
                raise StudyError(source, f"{where}.engaged", f"{g!r} is not a loose gear of the base case "
                                                             f"(loose gears: {', '.join(sorted(map(str, loose)))})")
    labels = raw.get("labels", ["+".join(s) for s in sets])
    if not isinstance(labels, list) or len(labels) != len(sets) or not all(isinstance(x, str) for x in labels):
        raise StudyError(source, f"{where}.labels", f"give one string label per engaged entry ({len(sets)})")
    _distinct(source, f"{where}.labels", labels)
    return Axis(name, tuple(labels), tuple(((("shift", [{"time_s": 0.0, "engaged": list(s)}]),) for s in sets)))


def _distinct(source, where: str, values) -> None:
    shown = [json.dumps(v, sort_keys=True, default=str) for v in values]
    if len(set(shown)) != len(shown):
        raise StudyError(source, where, "a value is listed twice")


def _zips(source, raw, axes: dict) -> tuple[tuple[str, ...], ...]:
    if not isinstance(raw, list) or not all(isinstance(g, list) for g in raw):
        raise StudyError(source, "study.zip", "write zip = [[\"axis_a\", \"axis_b\"], ...]")
    seen = set()
    out = []
    for g in raw:
        for n in g:
            if n not in axes:
                raise StudyError(source, "study.zip", f"no axis is named {n!r}")
            if n in seen:
                raise StudyError(source, "study.zip", f"axis {n!r} is in two zip groups")
            seen.add(n)
        if len(g) < 2:
            raise StudyError(source, "study.zip", f"a zip group needs two axes or more, got {g!r}")
        lengths = {len(axes[n]) for n in g}
        if len(lengths) != 1:
            raise StudyError(source, "study.zip", "zipped axes need equal lengths: "
                                                  + ", ".join(f"{n} has {len(axes[n])}" for n in g))
        # keep the axes' file order inside the group
        out.append(tuple(n for n in axes if n in g))
    return tuple(out)


def _report(source, raw, axes) -> dict:
    if not isinstance(raw, dict):
        raise StudyError(source, "report", "must be a table")
    _known(source, "report", raw, _REPORT_KEYS)
    names = [a.name for a in axes]
    numeric = [a.name for a in axes if all(isinstance(v, numbers.Real) and not isinstance(v, bool)
                                           for v in a.labels)]
    x = raw.get("x", numeric[0] if numeric else None)
    rest = [n for n in names if n != x]
    lines = raw.get("lines", rest[0] if rest else None)
    panels = raw.get("panels", [n for n in rest if n != lines])
    for where, n in [("report.x", x), ("report.lines", lines)] + [("report.panels", p) for p in panels]:
        if n is not None and n not in names:
            raise StudyError(source, where, f"no axis is named {n!r} (axes: {', '.join(names)})")
    if x is not None and x not in numeric:
        raise StudyError(source, "report.x", f"axis {x!r} has values that are not numbers")
    metric = raw.get("metric", DEFAULT_METRIC)
    spectra = raw.get("spectra", [])
    if not isinstance(spectra, list) or not all(isinstance(c, str) and c for c in spectra):
        raise StudyError(source, "report.spectra", "give a list of channel names, e.g. [\"bearing/input_6208/y\"]")
    housing_x, housing_lines = _housing_roles(source, raw, axes, numeric, x, lines)
    return {"x": x, "lines": lines, "panels": list(panels), "metric": metric, "spectra": list(spectra),
            "housing_x": housing_x, "housing_lines": housing_lines}


def field_of(axis: Axis) -> str | None:
    """The case field a field axis sets (the one path of every label), else None."""
    paths = {tuple(p for p, _ in s) for s in axis.settings}
    if len(paths) == 1:
        (path,) = paths
        if len(path) == 1:
            return path[0]
    return None


def _housing_roles(source, raw: dict, axes, numeric: list[str], x, lines) -> tuple:
    """(x, lines) of the housing-noise figure: ``[report] housing_x`` / ``housing_lines``,
    by default the axis of engine.mean_speed_rpm (else ``x``) and the axis of
    engine.acceleration_amplitude_rad_s2 (else ``lines``, else the first other axis)."""
    names = [a.name for a in axes]
    by_field = {field_of(a): a.name for a in axes}
    hx = raw.get("housing_x", by_field.get(HOUSING_X_FIELD, x))
    if hx is not None and hx not in names:
        raise StudyError(source, "report.housing_x", f"no axis is named {hx!r} (axes: {', '.join(names)})")
    if hx is not None and hx not in numeric:
        raise StudyError(source, "report.housing_x", f"axis {hx!r} has values that are not numbers")
    if "housing_lines" in raw:
        hl = raw["housing_lines"]
        if hl not in names:
            raise StudyError(source, "report.housing_lines", f"no axis is named {hl!r} (axes: {', '.join(names)})")
        if hl == hx:
            raise StudyError(source, "report.housing_lines", f"{hl!r} is the x axis (report.housing_x) already")
        return hx, hl
    rest = [n for n in names if n != hx]
    hl = next((n for n in (by_field.get(HOUSING_LINES_FIELD), lines, *rest) if n is not None and n != hx), None)
    return hx, hl


def _culprit(case_field: str, seen) -> str | None:
    """The axis (``axis[name] = value``) or ``set`` whose field the case loader
    refused (its field ``mesh[0] (pair).backlash_mm`` read as ``mesh[0].backlash_mm``)."""
    import re
    plain = re.sub(r" \([^)]*\)", "", case_field)
    for target, owner in reversed(seen):
        t = str(target)
        if plain == t or plain.startswith(t + ".") or plain.startswith(t + "["):
            return owner
    return None


def _show(value) -> str:
    return value if isinstance(value, str) else json.dumps(value)


def _point_key(data: dict, model: str, end_time, settle_time: float, version: str,
               fatigue: dict | None = None, spectra=None) -> str:
    what = {"case": data, "model": model, "end_time_s": end_time, "settle_time_s": settle_time, "flexgear": version}
    # a changed [fatigue] or [report] spectra reruns the points; a study without them keeps its keys
    if fatigue is not None:
        what["fatigue"] = fatigue
    if spectra:
        what["spectra"] = list(spectra)
    blob = json.dumps(what, sort_keys=True, default=str)
    return hashlib.sha256(blob.encode()).hexdigest()[:16]
