"""Write a JSON Schema per message, so a client without this code can check what it sends.

Only the contract's own models are read here; WIRE.md, which also describes the router and
the sim, is written by :mod:`orchestrator.wire`.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from schemas.base import Message
from schemas.ndarray import Array
from schemas.topics import all_models


def _array_descriptions(model: type[Message], schema: dict[str, Any]) -> None:
    """Add each array field's rule (shape, dtypes, NaN) to its schema description."""
    for name, field in model.model_fields.items():
        spec = next((m for m in field.metadata if isinstance(m, Array)), None)
        if spec is None:
            continue
        prop = schema["properties"][name]
        rule = spec.describe()
        text = prop.get("description", "")
        if rule not in text:
            prop["description"] = f"{text.rstrip('.')}; {rule}." if text else f"{rule}."


def export_schemas(folder: Path) -> list[Path]:
    """Write ``<Model>.schema.json`` for every message model into ``folder``; return them."""
    folder.mkdir(parents=True, exist_ok=True)
    written = []
    for model in all_models():
        schema = model.model_json_schema()
        _array_descriptions(model, schema)
        path = folder / f"{model.__name__}.schema.json"
        path.write_text(json.dumps(schema, indent=2, ensure_ascii=False) + "\n")
        written.append(path)
    return written
