"""Robot models: descriptions, the registry, MJCF generation and the engine mapping."""
