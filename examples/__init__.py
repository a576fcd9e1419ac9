"""foonkit's bundled examples (data only), installed as ``foonkit.examples``; see
``foonkit.resources``."""
