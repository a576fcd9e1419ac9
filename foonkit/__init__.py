"""foonkit: demonstrations to FOON plan graphs, checked, compared and executed."""

__version__ = "0.1.0"
