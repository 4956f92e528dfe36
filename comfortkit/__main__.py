"""`python -m comfortkit` is the `comfort` command."""

from comfortkit.cli import main

main()
