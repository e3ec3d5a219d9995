"""Command-line entry points; installed as ``fluidrl.cli`` (see pyproject.toml)."""
