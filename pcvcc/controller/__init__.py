"""The PCVCC law: criterion (Eqs. 18-21), DNN right-hand sides (Eqs. 27, 37) and the sampled step."""
