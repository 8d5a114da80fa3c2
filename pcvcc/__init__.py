"""pcvcc: the PCVCC velocity controller for double-arm mobile robots, generated to C."""

__version__ = "0.1.0"
