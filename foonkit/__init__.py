"""foonkit: demonstrations to FOON plan graphs, checked, compared and executed.

The version is written here only; the package metadata reads it from here.
"""

__version__ = "0.3.0"
