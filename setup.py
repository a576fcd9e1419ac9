"""Package discovery for the split layout: ``recognizers/`` and ``executors/`` at the top level
install as ``foonkit.recognizers`` and ``foonkit.executors`` (see DESIGN.md, Layout)."""

from setuptools import find_packages, setup

MAPPED = {"foonkit.recognizers": "recognizers", "foonkit.executors": "executors"}

packages = ["foonkit", *(f"foonkit.{p}" for p in find_packages("foonkit"))]
for name, folder in MAPPED.items():
    packages += [name, *(f"{name}.{p}" for p in find_packages(folder))]

setup(packages=packages, package_dir={"foonkit": "foonkit", **MAPPED})
