"""The `picksim` command line (`main`) and one module per subcommand. Imports everything below
it; nothing imports it.
"""
