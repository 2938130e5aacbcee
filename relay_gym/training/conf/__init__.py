"""Shipped YAML configs: BenchMARL relay tasks (task/relay/), relay-train MARL defaults (marl/), and the Hydra entry (config.yaml)."""
