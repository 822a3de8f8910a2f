"""The ``cosim`` command line: one module per subcommand (see ``cosim.cli.main``)."""
