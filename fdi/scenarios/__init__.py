"""What is simulated: scenario files, the operating envelope and its sampler, Monte Carlo
fault schedules, and the cached batched sweep that runs them."""
