"""Shipped YAML configs: the BenchMARL relay tasks (``task/relay/``), relay-train's MARL defaults
(``marl/``) and the Hydra entry of the BenchMARL route (``config.yaml``)."""
