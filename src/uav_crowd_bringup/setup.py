from glob import glob

from setuptools import find_packages, setup

PACKAGE = "uav_crowd_bringup"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", glob("config/*")),
    ],
    install_requires=["setuptools"],
    zip_safe=False,
    description="The uav-crowd launcher and demo.",
    license="Apache-2.0",
    entry_points={"console_scripts": [
        "launch = uav_crowd_bringup.launcher:main",
        "demo = uav_crowd_bringup.demo:main",
        "params = uav_crowd_bringup.params_cli:main",
        "keystore = uav_crowd_bringup.keystore_cli:main",
    ]},
)
