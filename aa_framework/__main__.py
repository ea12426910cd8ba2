"""``python -m aa_framework`` is the same as ``aa``."""

from .cli import main

if __name__ == "__main__":
    main()
