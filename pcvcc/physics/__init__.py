"""The robot in MuJoCo: a physics plant behind the world interface the Python and FMU backends use."""
