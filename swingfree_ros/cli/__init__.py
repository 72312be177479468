"""The `swingfree` command: one module per subcommand group (cmd_*.py)."""
