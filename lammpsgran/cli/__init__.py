"""The ``lammpsgran`` command: one module per subcommand, shared options and exit codes in
:mod:`.common`."""
