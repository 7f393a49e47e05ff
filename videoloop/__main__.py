"""``python -m videoloop`` runs the command line."""

from .cli import main

main()
