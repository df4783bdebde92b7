from setuptools import find_packages, setup

package_name = "ship_analysis"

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
    description="Metrics and figures of a run, read from its bag.",
    license="Apache-2.0",
)
