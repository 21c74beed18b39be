"""Subcommands of the ``navviz`` CLI, one module per job (registered in ``navviz.cli``)."""
