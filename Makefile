# Quick start: `make sim` runs the paper's experiments in the simulator,
# `make test` runs the whole test suite. Both set themselves up first.
.PHONY: setup sim test bench
setup:
	bash scripts/setup.sh
sim: setup
	.venv/bin/mitotiani sim --out results --force
test: setup
	.venv/bin/ruff check .
	.venv/bin/python -m pytest
bench: setup
	.venv/bin/python benchmarks/run_all.py
