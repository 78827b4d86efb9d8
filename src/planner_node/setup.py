from glob import glob

from setuptools import find_packages, setup

PACKAGE = "planner_node"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
    ],
    package_data={PACKAGE: ["data/*", "data/**/*"]},
    include_package_data=True,
    install_requires=["setuptools"],
    zip_safe=False,
    description="Route cost J (eq. 7), A*, GA, ACO (eqs. 8-9) and the GA-ACO hybrid, served as the PlanRoute service.",
    license="Apache-2.0",
    entry_points={"console_scripts": [
        "planner = planner_node.node:main",
    ]},
)
