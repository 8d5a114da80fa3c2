"""A run end to end (layer "runs"): set up, run on a backend, write the log, JSON and figures
(`session`), the metrics (`metrics`), the figures (`plots`), the results table (docs/results.md)
(`results`) and `pcvcc check-model` (`model_check`)."""
