"""sphtest: a test suite for SPH codes."""
__version__ = "0.1.0"
