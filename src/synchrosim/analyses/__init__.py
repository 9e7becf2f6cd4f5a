"""Studies built on the solvers: sweeps, design limits, the thesis report."""
