"""A results table's metadata: ``<table>-metadata.json`` beside it (``results.csv.gz-metadata.json``), the W3C "CSV on the Web"
(CSVW, https://www.w3.org/TR/tabular-metadata/) description of the table, with each
column's unit.

The units are not written into results.csv itself: a second header line, even a comment,
breaks every reader that takes the line after the header as data (``csv.reader``, pandas
without ``comment=``, the users' scripts) and would change the bytes the paper's digests
hash. CSVW's own rule for finding a CSV's metadata is this file name (``<csv>-metadata.json``
in the same folder). Each column has its ``titles`` (the header's name, ``plant.q[0]``), a
``datatype`` (``double``) and ``schema:unitText`` (schema.org's unit as text, ``N.m``; ""
when the signal has no unit); time is in s. ``Results.read`` takes units from it when
summary.json has none.
"""
from __future__ import annotations

import json
from pathlib import Path

#: CSVW's name for the metadata of a table (``<table>-metadata.json``)
SUFFIX = "-metadata.json"
CONTEXT = "http://www.w3.org/ns/csvw"


def metadata_path(table: Path) -> Path:
    """Where the metadata of ``table`` (results.csv) is: ``results.csv-metadata.json``."""
    return table.with_name(table.name + SUFFIX)


def table_metadata(table_name: str, names: list[str], units: dict[str, str]) -> dict:
    """The CSVW description of a results table: its columns ``names`` (``time`` then
    ``<block>.<port>[i]``), each with the unit of its signal in ``units`` (by signal name,
    ``plant.q``)."""
    columns = []
    for name in names:
        unit = "s" if name == "time" else units.get(name.split("[")[0], "")
        columns.append({"titles": name, "datatype": "double", "schema:unitText": unit})
    return {"@context": CONTEXT, "url": table_name, "dc:title": "cosim run results",
            "tableSchema": {"columns": columns}}


def write_metadata(path: Path, table_name: str, names: list[str],
                   units: dict[str, str]) -> None:
    """Write ``table_metadata`` as JSON to ``path``."""
    path.write_text(json.dumps(table_metadata(table_name, names, units), indent=1) + "\n")


def read_units(table: Path) -> dict[str, str]:
    """The unit of each signal (``plant.q``: ``rad``) from the metadata beside ``table``;
    {} if there is none or it is not a table description this module writes (nothing
    raised: the units are an addition, the table reads without them)."""
    path = metadata_path(table)
    if not path.is_file():
        return {}
    try:
        columns = json.loads(path.read_text())["tableSchema"]["columns"]
        units = {}
        for column in columns:
            name = str(column["titles"])
            if name != "time":
                units.setdefault(name.split("[")[0], str(column.get("schema:unitText", "")))
        return units
    except (OSError, ValueError, KeyError, TypeError):
        return {}
