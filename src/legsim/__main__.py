"""``python -m legsim``: the same as the ``legsim`` command."""

from legsim.app.cli.main import main

if __name__ == "__main__":
    main()
