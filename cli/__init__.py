"""The `meco` command: the one place that puts the layers together (service, workers, stand-in, benchmarks)."""
