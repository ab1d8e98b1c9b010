# Benchmarks (Google Benchmark)
