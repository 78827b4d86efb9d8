# The two commands of the README: `make demo` and `make test`. Both bootstrap first
# (venv, pinned wheels, colcon build); a second run with nothing changed takes seconds.
SHELL := /bin/bash
ENV := source tools/env.sh &&

.PHONY: bootstrap demo test paper paper-quick benchmarks clean docs checkpoints-local image container-demo container-two-hosts

bootstrap:
	@tools/bootstrap.sh

demo: bootstrap
	@$(ENV) python -m uav_crowd_bringup.demo $(ARGS)

test: bootstrap
	@$(ENV) python -m pytest $(ARGS)

# Containers (docker/): the image with podman (runc) or Docker, whichever engine answers; the
# compose services for a short demo checked against the runner; the same across two network
# namespaces. Each prints one JSON line (docs/running.md, "Containers").
image:
	@nice -n 10 python3 tools/image.py $(IMAGE_ARGS)   # not ARGS: container-demo passes its own

container-demo: bootstrap image
	@$(ENV) python benchmarks/container_demo.py $(ARGS)

container-two-hosts: bootstrap image
	@$(ENV) python benchmarks/container_demo.py --two-hosts --no-rebuild $(ARGS)

clean:
	rm -rf build install log

paper: bootstrap
	@$(ENV) python -m uav_crowd_eval.cli $(ARGS)

paper-quick: bootstrap  # into results-quick/ (never results/)
	@$(ENV) python -m uav_crowd_eval.cli --quick $(ARGS)

docs: bootstrap
	@$(ENV) python -m uav_crowd_bringup.catalog > docs/parameters.md

# The `local` observation mode checkpoints: 5 UAVs sharing each training map and the network
# (conflict penalty), seed 0, 128x128 MLPs; PPO 3M transitions (about 2.5-3 min on 2 cores;
# ppo4_local 4M over 8192 training maps: with 1024 it scored 0.81 vs 0.93 on held-out seed 1000005),
# DQN 1.5M over 16 envs (about 5.5 min). Each JSON holds its config.
LOCAL_TRAIN := nice -n 10 python -m uav_agent.train_cli --obs-mode local --n-uavs 5 --hidden 128 128 --seed 0 --quiet --force
checkpoints-local: bootstrap
	@$(ENV) $(LOCAL_TRAIN) --algo ppo --action-set 8 --steps 3000000 --out runs/ppo8_local --name ppo8_local
	@$(ENV) $(LOCAL_TRAIN) --algo ppo --action-set 4 --steps 4000000 --pool-size 8192 --out runs/ppo4_local --name ppo4_local
	@$(ENV) $(LOCAL_TRAIN) --algo dqn --action-set 8 --steps 1500000 --n-envs 16 --out runs/dqn8_local --name dqn8_local
	@$(ENV) $(LOCAL_TRAIN) --algo dqn --action-set 4 --steps 1500000 --n-envs 16 --out runs/dqn4_local --name dqn4_local
	for n in ppo8_local ppo4_local dqn8_local dqn4_local; do cp runs/$$n/$$n.{pt,json,npz} src/uav_agent/uav_agent/data/checkpoints/; done
