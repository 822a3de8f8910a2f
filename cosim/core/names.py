"""Names a setting accepts that the CLI's parsers list in their ``--help``, in a module
that imports nothing: ``cosim --help`` builds every subcommand's parser, and
``cosim.core.settings`` (with dataclasses, hence inspect) costs ~30 ms more."""

#: ``simulation.solver``: the co-simulation master or the whole diagram as one ODE
SOLVERS = ("cosim", "monolithic")
