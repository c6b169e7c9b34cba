"""pip's build of ringjump (pyproject.toml): CMake builds the Python module `ringjump` and the
`ringjump` program in build-pip/; the module goes into site-packages, the program into the
environment's bin/ and the figure scripts into its share/ringjump/, where the program looks for
them. The version is CMake's (CMakeLists.txt's project line), the one place it is kept."""
import os
import re
import shutil
import subprocess
import sys

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

ROOT = os.path.dirname(os.path.abspath(__file__))
BUILD = os.path.join(ROOT, "build-pip")
FIGURE_SCRIPTS = ["tools/plots/render.py", "tools/plots/plot_calibration.py", "tools/plots/plot_reproduction.py",
                  "tools/plots/plot_sensitivity.py", "tools/plots/plot_work_precision.py"]


def cmake_version():
    with open(os.path.join(ROOT, "CMakeLists.txt"), encoding="utf-8") as cmake_lists:
        match = re.search(r"project\(ringjump VERSION ([0-9.]+)", cmake_lists.read())
    if not match:
        sys.exit("setup.py: no 'project(ringjump VERSION ...)' in CMakeLists.txt")
    return match.group(1)


class CMakeBuild(build_ext):
    """Builds the module and the program with CMake (the project's own build, tests left out)."""

    def build_extension(self, ext):
        if shutil.which("cmake") is None:
            sys.exit("setup.py: cmake is needed (Debian: tools/setup installs it)")
        generator = ["-G", "Ninja"] if shutil.which("ninja") else []
        subprocess.check_call(["cmake", "-S", ROOT, "-B", BUILD, *generator,
                               "-DCMAKE_BUILD_TYPE=Release", "-DRINGJUMP_TESTS=OFF",
                               f"-DPython3_EXECUTABLE={sys.executable}"])
        subprocess.check_call(["cmake", "--build", BUILD, "--parallel", str(os.cpu_count() or 1),
                               "--target", "ringjump_python", "ringjump"])
        built = [name for name in os.listdir(os.path.join(BUILD, "python"))
                 if name.startswith("ringjump.") and name.endswith(".so")]
        if len(built) != 1:
            sys.exit(f"setup.py: expected one module in {BUILD}/python, found {built}")
        target = self.get_ext_fullpath(ext.name)
        os.makedirs(os.path.dirname(target), exist_ok=True)
        shutil.copyfile(os.path.join(BUILD, "python", built[0]), target)


setup(
    version=cmake_version(),
    packages=[],  # the module is the extension alone; no Python packages in this tree
    py_modules=[],
    ext_modules=[Extension("ringjump", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    # Installed after the build: the program beside the environment's python, the scripts it runs.
    data_files=[("bin", ["build-pip/ringjump"]), ("share/ringjump", FIGURE_SCRIPTS)],
)
