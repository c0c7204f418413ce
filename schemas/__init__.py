"""Message models, key expressions, the msgpack codec and JSON Schema export for the bus."""
