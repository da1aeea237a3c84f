"""`pip install .`: the Python module mbkin (docs/python.md), the same source CMake builds
(python/mbkin_python.cpp), against this tree's headers, Eigen and nlohmann/json."""
import os
import re
import subprocess

from pybind11.setup_helpers import Pybind11Extension
from setuptools import setup

here = os.path.dirname(os.path.abspath(__file__))


def eigen_include():
    """Eigen's headers: pkg-config's, else Debian's /usr/include/eigen3."""
    try:
        flags = subprocess.run(["pkg-config", "--cflags-only-I", "eigen3"], capture_output=True, text=True,
                               check=True).stdout.split()
        return [f[2:] for f in flags if f.startswith("-I")]
    except (OSError, subprocess.CalledProcessError):
        return ["/usr/include/eigen3"]


with open(os.path.join(here, "include", "mbkin", "version.hpp")) as f:
    version = re.search(r'kVersionString\s*=\s*"([^"]+)"', f.read()).group(1)

setup(
    name="mbkin",
    version=version,
    description="Kinematic analysis of multibody systems (Haug's absolute coordinates): model files in, numpy arrays out",
    license="see LICENSE",
    python_requires=">=3.8",
    install_requires=["numpy"],
    ext_modules=[
        Pybind11Extension(
            "mbkin",
            ["python/mbkin_python.cpp"],
            include_dirs=[os.path.join(here, "include"), os.path.join(here, "python")] + eigen_include(),
            cxx_std=17,
            # -O2, as the CMake build (python/CMakeLists.txt), or MBKIN_PYTHON_OPTIMIZATION (-O3: the
            # library's Release flags, about 1.4x faster simulations, docs/python.md "Speed"); NDEBUG
            # as a Release build
            extra_compile_args=os.environ.get("MBKIN_PYTHON_OPTIMIZATION", "-O2").split() + ["-g0"],
            define_macros=[("NDEBUG", None)],
        )
    ],
    # setuptools' work folder, away from the CMake build folder the README names (build/)
    options={"build": {"build_base": "build-pip"}},
)
