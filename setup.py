"""Package discovery for the split layout (DESIGN.md, Layout): the top-level folders
``recognizers/`` and ``executors/`` install as ``foonkit.recognizers`` and
``foonkit.executors``; the data folders ``examples/`` and ``schemas/`` install as
``foonkit.examples`` and ``foonkit.schema_files`` (found through ``foonkit.resources``)."""

from setuptools import find_namespace_packages, find_packages, setup

CODE = {"foonkit.recognizers": "recognizers", "foonkit.executors": "executors"}
DATA = {"foonkit.examples": "examples", "foonkit.schema_files": "schemas"}

packages = ["foonkit", *(f"foonkit.{p}" for p in find_packages("foonkit"))]
for name, folder in CODE.items():
    packages += [name, *(f"{name}.{p}" for p in find_packages(folder))]
# data folders: each subfolder is listed too, so that setuptools ships its files as data
data_packages = []
for name, folder in DATA.items():
    data_packages += [
        name,
        *(f"{name}.{p}" for p in find_namespace_packages(folder, exclude=["*__pycache__*"])),
    ]
packages += data_packages

setup(
    packages=packages,
    package_dir={"foonkit": "foonkit", **CODE, **DATA},
    package_data={
        "foonkit": ["py.typed"],
        "foonkit.domains": ["*.yaml"],
        **{name: ["*"] for name in data_packages},
    },
    exclude_package_data={"": ["__pycache__", "*.pyc"]},
)
