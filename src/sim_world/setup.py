import os
from glob import glob

from setuptools import find_packages, setup

PACKAGE = "sim_world"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/scenarios", [p for p in glob("sim_world/data/scenarios/*") if os.path.isfile(p)]),
        ("share/" + PACKAGE + "/scenarios/families", glob("sim_world/data/scenarios/families/*")),
    ],
    package_data={PACKAGE: ["data/*", "data/**/*"]},
    include_package_data=True,
    install_requires=["setuptools"],
    zip_safe=False,
    description="Grid-world simulator of the crowdsourced multi-UAV logistics scenario, its stressors, MCAP recording and replay, and the world node.",
    license="Apache-2.0",
    entry_points={"console_scripts": [
        "world_node = sim_world.node:main",
        "recorder = sim_world.recording.recorder:main",
        "bag_summary = sim_world.recording.summary:main",
        "bag_replay = sim_world.recording.replay:main",
        "bag_render = sim_world.viz.render:main",
        "viz = sim_world.viz.node:main",
    ]},
)
