"""``python -m aa_framework`` is the same as ``aa``."""

from .cli import script

if __name__ == "__main__":
    script()
