"""semba: red-teaming vision-guided robot grasping."""

__version__ = "0.1.0"
