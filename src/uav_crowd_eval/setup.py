from setuptools import find_packages, setup

PACKAGE = "uav_crowd_eval"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    description="Episode runner and batch evaluator: the paper's Tables 5-8, ablation and Figures 8-12.",
    license="Apache-2.0",
    entry_points={"console_scripts": ["paper = uav_crowd_eval.cli:main"]},
)
