"""Write a JSON Schema per message and WIRE.md, so a client without this code can decode the bus."""

from __future__ import annotations

import json
from pathlib import Path

from schemas.ndarray import WIRE_DTYPES
from schemas.topics import TOPICS, all_models

_WIRE = """# The visuomotor wire format

Every payload on the bus is one **msgpack** map: a message whose fields are those of its JSON
Schema in this folder (`<Model>.schema.json`). Every message carries `schema_version` (int),
`seq` (int, per publisher) and `stamp_s` (float, sim time in seconds).

- Nested models are msgpack maps; tuples and lists are msgpack arrays; strings are UTF-8.
- A numpy array is a map `{{"dtype": str, "shape": [int, ...], "data": bin}}`: `data` holds
  the array's bytes in C order; `dtype` is a numpy type string, one of {dtypes}.
  In Python: `np.frombuffer(m["data"], m["dtype"]).reshape(m["shape"])`.
- Floats are finite unless they sit in an array (flow uses NaN for an ambiguous window).
- A payload larger than 40 MiB, or one that does not validate, is dropped and counted.

## Keys

Key expressions are `/`-separated; `*` stands for one chunk (world, robot, service).

| key | model | published by | read by |
| --- | --- | --- | --- |
{rows}

Queryables (`description`, `health`) answer a zenoh `get` with one such payload. Liveliness
tokens `vm/<world>/alive/<service>/<robot>` say which services are up.
"""


def export(folder: Path) -> list[Path]:
    """Write every schema and WIRE.md into ``folder``; return the files written."""
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for model in all_models():
        path = folder / f"{model.__name__}.schema.json"
        path.write_text(json.dumps(model.model_json_schema(), indent=2) + "\n")
        written.append(path)
    rows = "\n".join(
        f"| `{t.pattern}` | {t.model.__name__}{' (queryable)' if t.queryable else ''} "
        f"| {', '.join(sorted(t.publishers))} | {', '.join(sorted(t.subscribers))} |"
        for t in TOPICS
    )
    wire = folder / "WIRE.md"
    wire.write_text(_WIRE.format(dtypes=", ".join(f"`{d}`" for d in WIRE_DTYPES), rows=rows))
    written.append(wire)
    return written
