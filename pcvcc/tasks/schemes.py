"""The schemes a task can run: the PCVCC criterion, or the min-norm baseline (kappa = 0)."""

SCHEMES = ("pcvcc", "min-norm")

