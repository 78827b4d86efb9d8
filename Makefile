# The two commands of the README: `make demo` and `make test`. Both bootstrap first
# (venv, pinned wheels, colcon build); a second run with nothing changed takes seconds.
SHELL := /bin/bash
ENV := source tools/env.sh &&

.PHONY: bootstrap demo test paper paper-quick benchmarks clean docs

bootstrap:
	@tools/bootstrap.sh

demo: bootstrap
	@$(ENV) python -m uav_crowd_bringup.demo $(ARGS)

test: bootstrap
	@$(ENV) python -m pytest $(ARGS)

clean:
	rm -rf build install log

paper: bootstrap
	@$(ENV) python -m uav_crowd_eval.cli $(ARGS)

paper-quick: bootstrap  # into results-quick/ (never results/)
	@$(ENV) python -m uav_crowd_eval.cli --quick $(ARGS)

docs: bootstrap
	@$(ENV) python -m uav_crowd_bringup.catalog > docs/parameters.md
