"""The one version number of chassisopt.

The package (``chassisopt.__version__``), its distribution metadata
(``pyproject.toml`` reads this file), the documentation (``docs/conf.py``), the
surrogate files and the report's set-up table all take it from here, so that a
study records the version of the code that computed it, installed or not.
"""

__version__ = "0.1.0"
