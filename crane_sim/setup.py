"""crane_sim for setuptools and colcon (ament_python): the metadata is in setup.cfg."""

from setuptools import setup

setup()
