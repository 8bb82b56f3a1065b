"""Installs the contrail Python package from the source tree, with no package index:

    pip install --no-build-isolation ./python

builds the extension with CMake (the whole library, Release, about 3 minutes on
2 cores) and installs it with the pure-Python files. With CONTRAIL_BUILD_DIR
set to a CMake build folder (absolute, or relative to the repository root) that already holds the extension
(BUILD/python/contrail/_contrail*.so, e.g. after ./scripts/quickstart.sh:
CONTRAIL_BUILD_DIR=build), that build is installed instead, without
recompiling. Needs Debian's python3-setuptools, python3-wheel (python3-pip pulls
both) and the build dependencies of scripts/packages.txt.
"""

import glob
import os
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)


def version() -> str:
    with open(os.path.join(ROOT, "CMakeLists.txt"), encoding="utf-8") as f:
        for line in f:
            if line.startswith("project(contrail VERSION"):
                return line.split("VERSION")[1].split()[0]
    return "0.0.0"


class CMakeBuild(build_ext):
    """Builds contrail._contrail with the project's CMake (or takes a prebuilt one)."""

    def build_extension(self, ext: Extension) -> None:
        build_dir = os.environ.get("CONTRAIL_BUILD_DIR")
        if build_dir:
            # Relative to the repository root (pip runs this from python/).
            build_dir = os.path.join(ROOT, build_dir) if not os.path.isabs(build_dir) else build_dir
        else:
            build_dir = os.path.abspath(os.path.join(self.build_temp, "cmake"))
            jobs = os.environ.get("CMAKE_BUILD_PARALLEL_LEVEL", str(os.cpu_count() or 1))
            subprocess.check_call(
                [
                    "cmake",
                    "-S",
                    ROOT,
                    "-B",
                    build_dir,
                    "-DCMAKE_BUILD_TYPE=Release",
                    "-DCONTRAIL_BUILD_PYTHON=ON",
                    "-DCONTRAIL_BUILD_TESTS=OFF",
                    "-DCONTRAIL_BUILD_BENCHMARKS=OFF",
                    "-DCONTRAIL_BUILD_EXAMPLES=OFF",
                    "-DCONTRAIL_BUILD_APPS=OFF",
                    f"-DPython3_EXECUTABLE={sys.executable}",
                ]
            )
            subprocess.check_call(["cmake", "--build", build_dir, "--target", "contrail_python", "-j", jobs])
        built = glob.glob(os.path.join(build_dir, "python", "contrail", "_contrail*.so"))
        if not built:
            raise RuntimeError(
                f"contrail: no extension in {build_dir}/python/contrail (build the target contrail_python there, "
                "or unset CONTRAIL_BUILD_DIR)"
            )
        target = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        shutil.copyfile(built[0], target)
        # The URDF parser module, loaded by the extension from its own folder.
        module = os.path.join(os.path.dirname(built[0]), "libcontrail_urdf_parser.so")
        if not os.path.exists(module):
            raise RuntimeError(f"contrail: no {module} (build the target contrail_python there)")
        shutil.copyfile(module, os.path.join(os.path.dirname(target), "libcontrail_urdf_parser.so"))


setup(
    name="contrail",
    version=version(),
    description="Contraction-based robust tracking control for uncertain mechanical systems",
    packages=["contrail"],
    package_data={"contrail": ["py.typed", "*.pyi"]},
    ext_modules=[Extension("contrail._contrail", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    python_requires=">=3.8",
    install_requires=["numpy"],
    zip_safe=False,
)
