"""Runnable scripts: thesis reproduction, GA / CMA-ES / PPO, the benchmark."""
