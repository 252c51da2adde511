import glob

from setuptools import find_packages, setup

PACKAGE = "lvs_ros"

setup(
    name=PACKAGE,
    version="0.1.0",
    packages=find_packages(include=[PACKAGE, PACKAGE + ".*"]),
    data_files=[
        ("share/ament_index/resource_index/packages", ["resource/" + PACKAGE]),
        ("share/" + PACKAGE, ["package.xml"]),
        ("share/" + PACKAGE + "/config", glob.glob("config/*.yaml") + glob.glob("config/*.xml")),
        ("share/" + PACKAGE + "/urdf", glob.glob("urdf/*.urdf")),
        ("share/" + PACKAGE + "/launch", glob.glob("launch/*.launch.py")),
    ],
    install_requires=["setuptools"],
    zip_safe=True,
    maintainer="lvs_ros maintainers",
    maintainer_email="maintainers@lvs-ros.org",
    description="Linear visual servoing of a humanoid leg on ROS 2 Jazzy",
    license="Apache-2.0",
    entry_points={
        "console_scripts": [
            "stereo_camera = lvs_ros.nodes.stereo_camera:main",
            "blob_tracker = lvs_ros.nodes.blob_tracker:main",
            "binocular_space = lvs_ros.nodes.binocular_space:main",
            "lvs_controller = lvs_ros.nodes.lvs_controller:main",
            "hoap1_bridge = lvs_ros.nodes.hoap1_bridge:main",
            "active_gaze = lvs_ros.nodes.active_gaze:main",
            "lvs = lvs_ros.cli.main:main",
        ],
    },
)
