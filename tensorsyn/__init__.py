"""tensorsyn: conditional postural synergies for dexterous robot hands."""

__version__ = "0.1.0"
