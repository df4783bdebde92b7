from glob import glob

from setuptools import find_packages, setup

package_name = "ship_bringup"
share = "share/" + package_name

setup(
    name=package_name,
    version="0.1.0",
    packages=find_packages(exclude=["test"]),
    package_data={package_name: ["scenarios/*.yaml", "foxglove/*.json"]},
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + package_name]),
        (share, ["package.xml", "README.md"]),
        # where ROS tools look (ros2 pkg prefix, get_package_share_directory); the package finds
        # them as package data wherever it is installed (ship_bringup.scenario)
        (share + "/scenarios", sorted(glob(package_name + "/scenarios/*.yaml"))),
        (share + "/foxglove", sorted(glob(package_name + "/foxglove/*.json"))),
        (share + "/launch", sorted(glob("launch/*.launch.py"))),
    ],
    install_requires=["setuptools"],
    extras_require={"test": ["pytest"]},
    zip_safe=False,
    maintainer="ship SIL developers",
    maintainer_email="ship-sil@example.org",
    description="Scenarios, views and the ship-sim runner that brings the ship SIL graph up.",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "ship-sim = ship_bringup.cli:console_main",
        ]
    },
)
