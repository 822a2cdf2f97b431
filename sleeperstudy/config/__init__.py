"""pydantic models at the edge: run configuration, presets, study files."""
