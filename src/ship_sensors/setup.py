from setuptools import find_packages, setup

package_name = "ship_sensors"

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        ("share/" + package_name, ["package.xml"]),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},
    zip_safe=False,
    maintainer="ship SIL developers",
    maintainer_email="ship-sil@example.org",
    description="GNSS, IMU and compass models, the sensor node and the estimator node.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "sensor_node = ship_sensors.sensor_node:main",
            "estimator_node = ship_sensors.estimator_node:main",
        ]
    },
)
