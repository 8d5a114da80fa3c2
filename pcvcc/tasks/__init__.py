"""What gets generated and what every backend shares (layer "tasks"): the desired paths
(`paths`), the plant's formula and the Python plant (`plant`), the log's schema (`log`), the
schemes (`schemes`) and the configured robot with its start (`robots`)."""
