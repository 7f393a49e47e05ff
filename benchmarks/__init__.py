"""On-demand benchmarks for videoloop: ``python -m benchmarks.run [--quick]`` (see README.md)."""
