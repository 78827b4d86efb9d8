from glob import glob

from setuptools import find_packages, setup

PACKAGE = "edge_orchestrator"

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
    description="Edge orchestrator: task pool, reliability-aware dispatch (eqs. 11-14), incentives and Gini (eqs. 1-6), the reliability ledger.",
    license="Apache-2.0",
    entry_points={"console_scripts": [
        "orchestrator = edge_orchestrator.node:main",
        "ledger_verify = edge_orchestrator.ledger_cli:main",
    ]},
)
