"""`python -m comfortkit` is the `comfort` command."""

from comfortkit.cli.app import main

main()
