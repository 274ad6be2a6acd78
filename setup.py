"""pip's build of the Python module: the compiled part (_stereobs) by CMake, the rest from
python/stereobs. pyproject.toml holds the metadata; docs/python.md the commands.

The CMake build directory is $STEREOBS_BUILD_DIR, or build/ (the one ./dev uses); it is
configured there when it is not yet, and only the module's target is built. setuptools' own
build files go to build/python-package, beside CMake's.
"""
import glob
import os
import shutil
import subprocess

from setuptools import Distribution, setup
from setuptools.command.build_py import build_py

HERE = os.path.dirname(os.path.abspath(__file__))
BUILD = os.path.abspath(os.environ.get("STEREOBS_BUILD_DIR") or os.path.join(HERE, "build"))
PACKAGE_BUILD = os.path.join(BUILD, "python-package")


def run(args):
    print("stereobs:", " ".join(args), flush=True)
    subprocess.run(args, check=True, cwd=HERE)  # an argument vector: no shell


class BuildWithCMake(build_py):
    def run(self):
        if not os.path.isfile(os.path.join(BUILD, "CMakeCache.txt")):
            run(["cmake", "-S", HERE, "-B", BUILD, "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release"])
        run(["cmake", "--build", BUILD, "--target", "_stereobs", "stereobs_python"])
        super().run()
        target = os.path.join(self.build_lib, "stereobs")
        built = glob.glob(os.path.join(BUILD, "python", "stereobs", "_stereobs*.so"))
        if len(built) != 1:
            raise RuntimeError(f"expected one _stereobs module in {BUILD}/python/stereobs, "
                               f"found {built}")
        shutil.copy2(built[0], target)
        # report() runs the report script from the package, not from this checkout.
        shutil.copy2(os.path.join(HERE, "scripts", "report.py"), os.path.join(target, "report.py"))


class CompiledDistribution(Distribution):
    def has_ext_modules(self):  # a platform wheel: the module is compiled
        return True


os.makedirs(PACKAGE_BUILD, exist_ok=True)
setup(cmdclass={"build_py": BuildWithCMake}, distclass=CompiledDistribution,
      options={"build": {"build_base": PACKAGE_BUILD},
               "egg_info": {"egg_base": PACKAGE_BUILD}})
