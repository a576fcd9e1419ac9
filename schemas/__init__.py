"""The published JSON Schemas (data only), installed as ``foonkit.schema_files``; generated
from the pydantic models by ``foonkit schema``."""
