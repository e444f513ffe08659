"""The rows of an export: a message as one CSV row, a table as CSV text, and the export's file names.

A row is one message: `time_s` (log time from the recording's start, exact
to the nanosecond), `log_time_ns`, then the message's fields as the file
stores them (what `rhino-lab cat` prints), flattened with dotted names and
lists indexed (`joints.1.name`). Joint states are the one exception: the
angles are in degrees (`joints.1.position_deg`, `joints.1.velocity_deg_s`),
the unit of the lab. A camera frame's image bytes become `data_bytes` (their
size). Pure functions: `recordings.export` reads the recording and writes the files.

>>> flatten({"a": {"b": 1}, "c": [True, None], "d": "x"})
{'a.b': 1, 'c.0': True, 'c.1': None, 'd': 'x'}
>>> rel_time_text(2_500_000_001, 1_000_000_000)
'1.500000001'
>>> csv_file_name("/robot/joint_states"), frame_file_name(3, 12_345_678_901)
('robot_joint_states.csv', 'frame_00012.345s_00003.png')
"""

from __future__ import annotations

import base64
import binascii
import csv
import io
import math
import re
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

from recordings.finite_json import loads_finite
from recordings.summary import RawMessage
from rhino.topics.bus import CAMERA_IMAGE, JOINT_STATES, TOPICS

_SCHEMAS = {t.name: t.schema_name for t in TOPICS}
IMAGE_SCHEMA = _SCHEMAS[CAMERA_IMAGE]
JOINT_STATES_SCHEMA = _SCHEMAS[JOINT_STATES]
TIME_COLUMNS = ("time_s", "log_time_ns")
_JOINT_KEY = re.compile(r"^joints\.(\d+)\.(position|velocity)$")


def flatten(value: Any, prefix: str = "") -> dict[str, Any]:
    """Nested dicts and lists as one level: dotted names, list items by index.

    Empty dicts and lists give no column.

    >>> flatten([{"x": 1}, {"x": 2}], "p")
    {'p.0.x': 1, 'p.1.x': 2}
    """
    if isinstance(value, dict):
        items: Iterable[tuple[Any, Any]] = value.items()
    elif isinstance(value, list | tuple):
        items = enumerate(value)
    else:
        return {prefix: value}
    out: dict[str, Any] = {}
    for key, item in items:
        out.update(flatten(item, f"{prefix}.{key}" if prefix else str(key)))
    return out


def rel_time_text(log_time_ns: int, start_ns: int) -> str:
    """Seconds from `start_ns`, as exact decimal text (nine decimals)."""
    d = int(log_time_ns) - int(start_ns)
    sign, d = ("-", -d) if d < 0 else ("", d)
    return f"{sign}{d // 1_000_000_000}.{d % 1_000_000_000:09d}"


def message_data(m: RawMessage) -> Any:
    """The stored message as `rhino-lab cat` shows it: its JSON (a NaN or Infinity as None: an
    empty cell), or its bytes in base64."""
    if m.message_encoding == "json":
        try:
            return loads_finite(m.data)[0]
        except ValueError:
            pass
    return {"encoding": m.message_encoding, "data_base64": base64.b64encode(m.data).decode("ascii")}


def _joint_degrees(fields: dict[str, Any]) -> dict[str, Any]:
    """`joints.N.position` (rad) -> `joints.N.position_deg`, `velocity` -> `velocity_deg_s`."""
    out = {}
    for key, value in fields.items():
        match = _JOINT_KEY.match(key)
        if match and isinstance(value, int | float) and not isinstance(value, bool):
            suffix = "position_deg" if match.group(2) == "position" else "velocity_deg_s"
            out[f"joints.{match.group(1)}.{suffix}"] = math.degrees(value)
        else:
            out[key] = value
    return out


def message_row(m: RawMessage, start_ns: int) -> dict[str, Any]:
    """One CSV row of a message (see the module's docstring).

    >>> raw = RawMessage("/robot/joint_states", "foxglove.JointStates", "json", 3_000_000_000, 0, 0,
    ...                  b'{"joints":[{"name":"joint1","position":3.141592653589793}]}')
    >>> message_row(raw, 1_000_000_000)
    {'time_s': '2.000000000', 'log_time_ns': 3000000000, 'joints.0.name': 'joint1', 'joints.0.position_deg': 180.0}
    """
    data = message_data(m)
    if m.schema_name == IMAGE_SCHEMA and isinstance(data, dict) and isinstance(data.get("data"), str):
        data = dict(data)
        try:
            data["data_bytes"] = len(base64.b64decode(data.pop("data"), validate=True))
        except (binascii.Error, ValueError):
            data["data_bytes"] = None
    fields = flatten(data) if isinstance(data, dict | list) else {"value": data}
    if m.schema_name == JOINT_STATES_SCHEMA:
        fields = _joint_degrees(fields)
    fields = {k: v for k, v in fields.items() if k not in TIME_COLUMNS}
    return {"time_s": rel_time_text(m.log_time_ns, start_ns), "log_time_ns": m.log_time_ns, **fields}


@dataclass(frozen=True)
class Table:
    """Rows with the union of their columns, in the order they first appear (time first)."""

    columns: tuple[str, ...]
    rows: tuple[dict[str, Any], ...]


def table(messages: Iterable[RawMessage], start_ns: int) -> Table:
    """The rows of `messages` (any number of topics; usually one).

    >>> t = table([RawMessage("/a", "s", "json", 5, 0, 0, b'{"x":1}'),
    ...            RawMessage("/a", "s", "json", 7, 0, 0, b'{"x":2,"y":[3]}')], 5)
    >>> t.columns, [r["time_s"] for r in t.rows]
    (('time_s', 'log_time_ns', 'x', 'y.0'), ['0.000000000', '0.000000002'])
    """
    rows = [message_row(m, start_ns) for m in messages]
    columns: dict[str, None] = dict.fromkeys(TIME_COLUMNS)
    for row in rows:
        columns.update(dict.fromkeys(row))
    return Table(tuple(columns), tuple(rows))


def cell_text(value: Any) -> str:
    """A value as CSV text: JSON's spelling for true/false, "" for null, repr for floats.

    >>> [cell_text(v) for v in (True, None, 0.1, 3, "a,b")]
    ['true', '', '0.1', '3', 'a,b']
    """
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)  # the shortest text that reads back as the same float
    return str(value)


def csv_text(t: Table) -> str:
    """The table as CSV (a header row, then one line a row; missing cells empty)."""
    buf = io.StringIO()
    writer = csv.writer(buf, lineterminator="\n")
    writer.writerow(t.columns)
    for row in t.rows:
        writer.writerow([cell_text(row.get(c)) for c in t.columns])
    return buf.getvalue()


def csv_file_name(topic: str) -> str:
    """A file name for a topic's CSV: `/rhino/command` -> `rhino_command.csv`."""
    stem = re.sub(r"[^A-Za-z0-9._-]+", "_", topic).strip("_.") or "topic"
    return f"{stem}.csv"


def csv_file_names(topics: Sequence[str]) -> dict[str, str]:
    """One distinct file name for each topic (a suffix where two would clash).

    >>> csv_file_names(["/a/b", "/a_b"])
    {'/a/b': 'a_b.csv', '/a_b': 'a_b-2.csv'}
    """
    out: dict[str, str] = {}
    for topic in topics:
        name, n = csv_file_name(topic), 2
        while name in out.values():
            name = f"{csv_file_name(topic)[:-4]}-{n}.csv"
            n += 1
        out[topic] = name
    return out


def frame_file_name(index: int, rel_ns: int) -> str:
    """`frame_SSSSS.mmms_IIIII.png`: the time from the start (ms), then the frame's index."""
    rel_ns = max(0, int(rel_ns))
    return f"frame_{rel_ns // 1_000_000_000:05d}.{rel_ns // 1_000_000 % 1000:03d}s_{index:05d}.png"
