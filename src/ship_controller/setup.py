from setuptools import find_packages, setup

package_name = "ship_controller"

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
    description="Udwadia-Kalaba constraint force and uncertainty compensation, and the controller node.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "controller_node = ship_controller.controller_node:main",
            "baseline_controller_node = ship_controller.baseline_controller_node:main",
        ]
    },
)
