"""Synthetic IKEA demonstrations: part models (``parts``), the scripted assembly by a hand
proxy (``script``), headless rendering with pybullet's TinyRenderer (``render``), the ground
truth (``truth``) and the command's driver (``generate``). pybullet is imported only when a
recording is rendered (the ``sim`` extra)."""
