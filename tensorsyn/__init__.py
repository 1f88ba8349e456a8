"""tensorsyn: conditional postural synergies for dexterous robot hands."""

from tensorsyn import headless as _headless  # noqa: F401  first: picks MuJoCo's GL backend before mujoco loads

__version__ = "0.1.0"
