"""Parameter studies: a study file's axes over a base case, run on dask.distributed
(docs/study-format.md).

    import flexgear as fg
    table = fg.sweep("cases/six_speed_rattle_study.toml", workers=2)   # a pandas DataFrame

:mod:`~flexgear.study.fieldpath` (case fields by path), :mod:`~flexgear.study.spec`
(study files and their points), :mod:`~flexgear.study.point` (one point on a
worker), :mod:`~flexgear.study.execute` (the sweep), :mod:`~flexgear.study.table`,
:mod:`~flexgear.study.figures` and :mod:`~flexgear.study.report` (what it writes);
optional per-point outputs: :mod:`~flexgear.study.fatigue`, :mod:`~flexgear.study.spectra`,
:mod:`~flexgear.study.housing` (a housing's radiated noise, with
:mod:`~flexgear.study.housing_report`).
"""
