"""ament_python package definition of thrust_estimator."""

from glob import glob

from setuptools import find_packages, setup

PACKAGE = "thrust_estimator"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(exclude=["test", "test.*", "benchmarks"]),
    data_files=[
        ("share/ament_index/resource_index/packages", [f"resource/{PACKAGE}"]),
        (f"share/{PACKAGE}", ["package.xml"]),
        (f"share/{PACKAGE}/config", glob("config/*.yaml")),
        (f"share/{PACKAGE}/config/scenarios", glob("config/scenarios/*.yaml")),
        (f"share/{PACKAGE}/config/propellers", glob("config/propellers/*.yaml")),
    ],
    package_data={PACKAGE: ["py.typed"]},
    include_package_data=True,
    install_requires=["setuptools", "numpy", "rosbags", "PyYAML"],
    extras_require={"plot": ["matplotlib"]},
    zip_safe=True,
    maintainer="thrust_estimator developers",
    maintainer_email="dev@thrust-estimator.invalid",
    description="Four-quadrant propeller thrust estimation and shaft-speed control for ROS 2 Jazzy",
    license="Apache-2.0",
    tests_require=["pytest"],
    entry_points={
        "console_scripts": [
            "plant_simulator = thrust_estimator.nodes.entry:plant_simulator",
            "estimator = thrust_estimator.nodes.entry:estimator",
            "controller = thrust_estimator.nodes.entry:controller",
            "thrust-estimator = thrust_estimator.cli:main",
        ],
        "pytest11": ["thrust_estimator = thrust_estimator.testing.plugin"],
    },
)
