"""``python -m flagellum``: the command line, as the ``flagellum`` command."""

from flagellum.cli import main

if __name__ == "__main__":
    main()
