"""A design's numbers in a JSON file, as ``flexarm tune`` writes them in best.json: read back into the design they
describe, so that what a search found runs on every board by its file's name."""
from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

from flexarm.control.designs.margin import DESIGNS, MarginDesign
from flexarm.control.designs.nmpc import NMPC_DESIGNS, HandOverDesign, NMPCDesign
from flexarm.names import ARMS
from flexarm.presets import BENCHMARK_PLANTS, PLANTS

KINDS = {cls.__name__: cls for cls in (MarginDesign, HandOverDesign, NMPCDesign)}
"""The kinds of design a file may hold, by the name its ``kind`` gives."""


def design_table(design, numbers: bool = False) -> dict:
    """The table a design file holds for ``design``: its ``kind`` and fields (JSON's types); with ``numbers``, a
    hand-over's named parts written out as their numbers too (nothing left to a name)."""
    if numbers and isinstance(design, HandOverDesign):
        design = design.resolved()
    return json.loads(json.dumps({"kind": type(design).__name__, **dataclasses.asdict(design)}, default=float))


PARTS = {"tvlqr": (MarginDesign, DESIGNS), "nmpc": (NMPCDesign, NMPC_DESIGNS), "start": (None, DESIGNS)}
"""The fields that name another design, by their kind (None: a name only) and the designs of that name."""


def load_design(path: str, preset: str | None = None):
    """The design in the JSON file ``path``: its top-level ``design`` table (best.json's) or the file itself, with
    ``kind`` one of :data:`KINDS` and the kind's fields (a hand-over's ``tvlqr`` and ``nmpc`` a design's name or
    its table). Raises ValueError naming the file and the cause: unreadable, not JSON, no such kind, a field that
    is not the kind's, a value the design refuses, or, given the ``preset`` it is to be built for, a file made for
    the other arm (best.json names its preset, an exported design.json its arm)."""
    try:
        data = json.loads(Path(path).read_text())
    except OSError as exc:
        raise ValueError(f"design file {path!r} cannot be read: {exc.strerror or exc}") from None
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise ValueError(f"design file {path!r} is not JSON: {exc}") from None
    table = data.get("design", data) if isinstance(data, dict) else None
    if not isinstance(table, dict):
        raise ValueError(f"design file {path!r}: expected a JSON object with a design's fields")
    design = _design(dict(table), path)
    if preset is not None:
        _check_arm(data, path, preset)
    return design


def _check_arm(data: dict, path: str, preset: str) -> None:
    made = PLANTS[data["preset"]].params.actuated if data.get("preset") in PLANTS else ARMS.get(data.get("arm"))
    if made is not None and made != PLANTS[preset].params.actuated:
        name = next(k for k, v in ARMS.items() if v == made)
        presets = sorted(k for k in BENCHMARK_PLANTS if PLANTS[k].params.actuated == made)
        raise ValueError(f"design file {path!r} was made for the {name}, not {preset!r}'s arm: give --preset one of "
                         f"{presets}")


def _design(table: dict, path: str):
    kind = table.pop("kind", None)
    if kind not in KINDS:
        said = "has no kind; expected" if kind is None else f"kind {json.dumps(kind)} is not"
        raise ValueError(f"design file {path!r}: {said} one of {sorted(KINDS)}")
    cls = KINDS[kind]
    fields = {f.name for f in dataclasses.fields(cls)}
    unknown = sorted(set(table) - fields)
    if unknown:
        raise ValueError(f"design file {path!r}: {', '.join(unknown)} not a field of {kind} (its fields: {sorted(fields)})")
    for key, (part, names) in PARTS.items():  # a part by its numbers (a table) or by its name
        if part is not None and isinstance(table.get(key), dict):
            table[key] = _design({**table[key], "kind": part.__name__}, path)
        elif isinstance(table.get(key), str) and table[key] not in names:
            raise ValueError(f"design file {path!r}: {key} {table[key]!r} is not one of {sorted(names)}")
    defaults, types = cls(), {f.name: str(f.type) for f in dataclasses.fields(cls)}
    values = {k: _value(k, v, getattr(defaults, k), types[k], path) for k, v in table.items()}
    try:
        return cls(**values)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"design file {path!r}: {exc}") from None


def _value(key: str, value, default, annotation: str, path: str):
    """``value`` as the field whose default is ``default`` takes it (JSON's arrays as tuples), or ValueError naming
    the field and what it takes. A field whose default is None (the top's weights: the tracking's) takes None or
    what its annotation names. Numbers are finite; a weight (Q..., R..., rate) is >= 0, a torque weight R... > 0."""
    def number(v):
        return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)

    def weights(v):
        return isinstance(v, list) and len(v) == 4 and all(number(x) for x in v)

    weight = key.startswith(("Q", "R")) or key == "rate"
    if default is None:
        tuple_kind = annotation.startswith("tuple")
        ok, wants = (value is None or (weights(value) if tuple_kind else number(value)),
                     "null or " + ("4 finite numbers" if tuple_kind else "a finite number"))
    elif key in PARTS and PARTS[key][0] is not None:
        kind = PARTS[key][0]
        ok, wants = isinstance(value, (str, kind)), f"a design's name or a {kind.__name__}'s table"
    elif isinstance(default, bool):
        ok, wants = isinstance(value, bool), "true or false"
    elif isinstance(default, int):  # a count of samples or iterations
        ok, wants = number(value) and float(value).is_integer(), "a whole number"
        value = int(value) if ok else value
    elif number(default):
        ok, wants = number(value), "a finite number"
    elif isinstance(default, tuple):
        ok, wants = weights(value), "4 finite numbers"
    else:
        ok, wants = isinstance(value, type(default)), f"a {type(default).__name__}"
    if ok and weight and value is not None:
        smallest = min(value) if isinstance(value, list) else value
        ok, wants = (smallest > 0, "> 0") if key.startswith("R") else (smallest >= 0, ">= 0")
    if not ok:
        raise ValueError(f"design file {path!r}: {key} = {json.dumps(value)} is not {wants}")
    return tuple(value) if isinstance(value, list) else value
