from setuptools import find_packages, setup

PACKAGE = "uav_crowd_common"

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
    description="Topic names, QoS, parameter descriptors and the node run loop shared by uav-crowd nodes.",
    license="Apache-2.0",
)
