from setuptools import find_packages, setup

package_name = "ship_sweep"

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
    description="Robustness sweeps: design, batched engine, Dask execution, report, replay.",
    license="Apache-2.0",
    entry_points={"ship_sim.verbs": ["sweep = ship_sweep.execution", "benchmark = ship_sweep.benchmark"]},
)
