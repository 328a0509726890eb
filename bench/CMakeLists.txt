# benchmarks: added below
