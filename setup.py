"""Package layout only; all metadata lives in pyproject.toml.

conf/ and cli/ sit at the top of the repository, where Hydra users look for them, but install as
``fluidrl.conf`` and ``fluidrl.cli``: a regular install then finds the configs via
``pkg://fluidrl.conf`` and puts no top-level ``conf`` or ``cli`` module into site-packages.
pyproject.toml's find directive cannot add such remapped packages to the ones it finds, hence this
file.
"""

from setuptools import find_packages, setup

setup(
    packages=find_packages(include=["fluidrl", "fluidrl.*"]) + ["fluidrl.conf", "fluidrl.cli"],
    package_dir={"fluidrl.conf": "conf", "fluidrl.cli": "cli"},
)
