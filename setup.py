"""ament_python package gear_vibration_sim (builds with colcon, installs with pip)."""

import xml.etree.ElementTree as ET
from glob import glob
from pathlib import Path

from setuptools import find_packages, setup

PACKAGE = "gear_vibration_sim"
# The version is written once, in package.xml (where ROS reads it).
VERSION = ET.parse(Path(__file__).with_name("package.xml")).findtext("version")

setup(
    name=PACKAGE,
    version=VERSION,
    packages=find_packages(exclude=["test", "test.*", "benchmarks"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/config/paper", glob("config/paper/*.yaml")),
        (f"share/{PACKAGE}/config/foxglove", glob("config/foxglove/*.json")),
        (f"share/{PACKAGE}/launch", glob("launch/*.launch.py")),
    ],
    python_requires=">=3.10",
    # Ranges here; the tested versions are pinned in constraints.txt (scripts/bootstrap.sh).
    # rosbags: CDR and type hashes of recordings (recordings/ reads them without ROS);
    # dask.distributed runs datasets, pyarrow writes their Parquet files.
    install_requires=["setuptools", "numpy>=2.1", "scipy>=1.10", "numba>=0.59", "mcap>=1.1",
                      "zstandard", "pyyaml", "matplotlib>=3.6", "rosbags>=0.10",
                      "dask[distributed]>=2024.1", "pyarrow>=14"],
    extras_require={
        # ROS 2 Jazzy from PyPI wheels, for a venv without a ROS install.
        "ros-wheels": ["ros-jazzy-rclpy[fastrtps]", "ros-jazzy-common-interfaces",
                       "ros-jazzy-rosgraph-msgs"],
        "test": ["pytest", "ruff", "mypy"],
    },
    zip_safe=True,
    maintainer="gear_vibration_sim developers",
    maintainer_email="maintainers@users.noreply.github.com",
    description="Real-time gear-bearing vibration simulator (fractal mesh stiffness, sliding "
                "friction, backlash) publishing a virtual vibration sensor.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "gear_vibration_node = gear_vibration_sim.ros.node:main",
            "gear_vibration_fleet = gear_vibration_sim.ros.fleet:main",
            "gear-vibration-sim = gear_vibration_sim.cli:main",
        ],
    },
)
