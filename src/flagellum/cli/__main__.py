"""``python -m flagellum.cli``: the same as the ``flagellum`` command."""

from flagellum.cli import main

main()
