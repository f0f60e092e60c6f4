"""R.D: software for an autonomous hospital delivery robot."""

__version__ = "0.1.0"
