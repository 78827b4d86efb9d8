from glob import glob

from setuptools import find_packages, setup

PACKAGE = "uav_agent"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/checkpoints", glob("uav_agent/data/checkpoints/*")),
    ],
    package_data={PACKAGE: ["data/*", "data/**/*"]},
    include_package_data=True,
    install_requires=["setuptools"],
    zip_safe=False,
    description="UAV agent: observation, PPO and DQN navigation policies (PyTorch), training CLI, shipped checkpoints and the agent node.",
    license="Apache-2.0",
    entry_points={"console_scripts": [
        "agent = uav_agent.node:main",
        "agents = uav_agent.container:main",
        "train = uav_agent.train_cli:main",
        "evaluate = uav_agent.evaluate_cli:main",
    ]},
)
