"""Reading and checking documents: one table of kinds (``kinds``), structural checks shared by
every kind (``structure``), one semantic checker per kind (``plan``, ``domain``, ``scene``,
``detections``) with one signature, and the loaders commands use (``load``). Import what you
use from its modules."""
