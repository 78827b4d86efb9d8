# The two commands of the README: `make demo` and `make test`. Both bootstrap first
# (venv, pinned wheels, colcon build); a second run with nothing changed takes seconds.
SHELL := /bin/bash
ENV := source tools/env.sh &&

.PHONY: bootstrap demo test paper paper-quick benchmarks clean docs checkpoints-local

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

# ppo8_local: PPO in the `local` observation mode, 5 UAVs sharing each training map and the
# network (conflict penalty), seed 0; about 2.5 min on 2 cores. Its JSON holds the config.
checkpoints-local: bootstrap
	@$(ENV) nice -n 10 python -m uav_agent.train_cli --algo ppo --action-set 8 --obs-mode local \
	  --n-uavs 5 --hidden 128 128 --steps 3000000 --seed 0 --out runs/ppo8_local --name ppo8_local --quiet
	cp runs/ppo8_local/ppo8_local.{pt,json,npz} src/uav_agent/uav_agent/data/checkpoints/
