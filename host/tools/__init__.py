"""Command-line tools: `python -m host.tools <command>`."""
