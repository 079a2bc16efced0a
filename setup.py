"""The files a colcon (ament_python) install puts beside the Python packages: the package
marker in the ament index, package.xml, the launch file, the parameters and the scenes.
Everything else is in pyproject.toml."""

from glob import glob

from setuptools import setup

PACKAGE = "cable_sim"

setup(data_files=[
    ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
    (f"share/{PACKAGE}", ["package.xml"]),
    (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
    (f"share/{PACKAGE}/config", glob("config/*.yaml")),
    (f"share/{PACKAGE}/scenes", glob("scenes/*.toml") + glob("scenes/*.csv")),
])
