"""A design's numbers in a JSON file, as ``flexarm tune`` writes them in best.json: read back into the design they
describe, so that what a search found runs on every board by its file's name."""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path

from flexarm.control.designs.margin import DESIGNS, MarginDesign
from flexarm.control.designs.nmpc import NMPC_DESIGNS, HandOverDesign, NMPCDesign

KINDS = {cls.__name__: cls for cls in (MarginDesign, HandOverDesign, NMPCDesign)}
"""The kinds of design a file may hold, by the name its ``kind`` gives."""


def design_table(design, numbers: bool = False) -> dict:
    """The table a design file holds for ``design``: its ``kind`` and fields (JSON's types); with ``numbers``, a
    hand-over's named parts written out as their numbers too (nothing left to a name)."""
    if numbers and isinstance(design, HandOverDesign):
        design = dataclasses.replace(design, tvlqr=DESIGNS.get(design.tvlqr, design.tvlqr),
                                     nmpc=NMPC_DESIGNS.get(design.nmpc, design.nmpc))
    return json.loads(json.dumps({"kind": type(design).__name__, **dataclasses.asdict(design)}, default=float))


def load_design(path: str):
    """The design in the JSON file ``path``: its top-level ``design`` table (best.json's) or the file itself, with
    ``kind`` one of :data:`KINDS` and the kind's fields (a hand-over's ``tvlqr`` a design name or a MarginDesign's
    table). Raises ValueError naming the file and the cause: unreadable, not JSON, no such kind, a field that
    is not the kind's, or a value the design refuses."""
    try:
        data = json.loads(Path(path).read_text())
    except OSError as exc:
        raise ValueError(f"design file {path!r} cannot be read: {exc.strerror or exc}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"design file {path!r} is not JSON: {exc}") from None
    table = data.get("design", data) if isinstance(data, dict) else None
    if not isinstance(table, dict):
        raise ValueError(f"design file {path!r}: expected a JSON object with a design's fields")
    return _design(dict(table), path)


def _design(table: dict, path: str):
    kind = table.pop("kind", None)
    if kind not in KINDS:
        raise ValueError(f"design file {path!r}: kind {kind!r} is not one of {sorted(KINDS)}")
    cls = KINDS[kind]
    fields = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(table) - fields)
    if unknown:
        raise ValueError(f"design file {path!r}: {', '.join(unknown)} not a field of {kind} (its fields: {sorted(fields)})")
    for key, kind in (("tvlqr", "MarginDesign"), ("nmpc", "NMPCDesign")):  # a hand-over's parts, by their numbers
        if cls is HandOverDesign and isinstance(table.get(key), dict):
            table[key] = _design({**table[key], "kind": kind}, path)
    defaults, types = cls(), {f.name: str(f.type) for f in dataclasses.fields(cls)}
    values = {k: _value(k, v, getattr(defaults, k), types[k], path) for k, v in table.items()}
    for key, names in (("tvlqr", DESIGNS), ("start", DESIGNS), ("nmpc", NMPC_DESIGNS)):
        if isinstance(values.get(key), str) and values[key] not in names:
            raise ValueError(f"design file {path!r}: {key} {values[key]!r} is not one of {sorted(names)}")
    try:
        return cls(**values)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"design file {path!r}: {exc}") from None


def _value(key: str, value, default, annotation: str, path: str):
    """``value`` as the field whose default is ``default`` takes it (JSON's arrays as tuples), or ValueError. A
    field whose default is None (the top's weights: the tracking's) takes None or what its annotation names."""
    def number(v):
        return isinstance(v, (int, float)) and not isinstance(v, bool)

    def weights(v):
        return isinstance(v, list) and len(v) == 4 and all(number(x) for x in v)

    if default is None:
        ok = value is None or (weights(value) if annotation.startswith("tuple") else number(value))
    elif key == "tvlqr":
        ok = isinstance(value, (str, MarginDesign))
    elif key == "nmpc":
        ok = isinstance(value, (str, NMPCDesign))
    elif isinstance(default, bool):
        ok = isinstance(value, bool)
    elif isinstance(default, int):  # a count of samples or iterations
        ok = number(value) and float(value).is_integer()
        value = int(value) if ok else value
    elif number(default):
        ok = number(value)
    elif isinstance(default, tuple):
        ok = weights(value)
    else:
        ok = isinstance(value, type(default))
    if not ok:
        raise ValueError(f"design file {path!r}: {key} = {value!r} is not a value of its kind "
                         f"(the default: {default!r})")
    return tuple(value) if isinstance(value, list) else value
