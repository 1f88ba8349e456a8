"""The launchers, one per experiment: ``python launchers/<name>.py``, ``python -m launchers.<name>``
or, installed, ``tensorsyn-<name>``."""
