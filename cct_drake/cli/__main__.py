"""``python -m cct_drake.cli``: the command line, as the ``cct-drake`` script runs it."""

from cct_drake.cli.main import main

main()
