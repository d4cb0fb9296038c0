"""Analysis of simulated runs: roll-over shape (Hansen transform, Pratt circle fit), energy return."""
