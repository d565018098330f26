"""dlam.bench: throughput benchmarks, run as ``python -m dlam.bench <subcommand>``."""
