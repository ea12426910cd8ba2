"""Data of the built-in domains, installed as the package ``aa_domains``."""
