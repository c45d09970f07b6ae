"""One module per ``host`` subcommand: ``HELP``, ``add_arguments(parser)``, ``run(args)``.

Command modules are thin: they parse the command line, call the library code
that does the work, and print. They never hold physics or file formats.
"""
