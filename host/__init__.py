"""scpg.host: the `scpg` command, the simulator runner and the tools for logs from a board."""
