"""Built-in plugins of aa-framework, installed as the package ``aa_plugins``."""
