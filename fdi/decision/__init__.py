"""From residual to declared fault: threshold design, threshold banks, the in-loop
decisions read back from a run, and declared-against-true scoring."""
