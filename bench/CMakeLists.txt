# Benchmarks are built with the project but only run on request (see bench/README.md).
