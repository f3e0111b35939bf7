"""The sbv wheel: CMake builds the module; the wheel mirrors an install
prefix, so that the module finds libsbv.so two folders up exactly as
after `cmake --install`:

    sbv.cpython-*.so, sbv.pyi          -> site-packages/
    lib/libsbv.so*, lib/sbv/*.so       -> PREFIX/lib/      (wheel data)
    share/sbv/{scenes,schemas}         -> PREFIX/share/sbv (wheel data)

SBV_CMAKE_BUILD_DIR: an existing CMake build to reuse (configured for
this interpreter); else one is configured under build/ (Release, no
tests or benchmarks).
"""
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

from setuptools import Extension, setup
from setuptools.command.build_ext import build_ext

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
VERSION = re.search(r"project\(sbv VERSION ([0-9.]+)", (ROOT / "CMakeLists.txt").read_text()).group(1)
DATA_FILES = []  # filled by the build, read by install_data (the same list)


class CMakeBuild(build_ext):
    def build_extension(self, ext):
        build = Path(os.environ.get("SBV_CMAKE_BUILD_DIR") or Path(self.build_temp).resolve() / "cmake")
        if not (build / "CMakeCache.txt").exists():
            subprocess.check_call(["cmake", "-S", str(ROOT), "-B", str(build), "-DCMAKE_BUILD_TYPE=Release",
                                   f"-DPython3_EXECUTABLE={sys.executable}", "-DSBV_BUILD_TESTS=OFF", "-DSBV_BUILD_BENCH=OFF"])
        subprocess.check_call(["cmake", "--build", str(build), "--target", "sbv_python", "sbv_oiio", "-j", str(os.cpu_count() or 2)])
        stage = Path(self.build_temp).resolve() / "stage"
        shutil.rmtree(stage, ignore_errors=True)
        subprocess.check_call(["cmake", "--install", str(build), "--prefix", str(stage)], stdout=subprocess.DEVNULL)
        modules = list(stage.glob("lib/python3*/*-packages/sbv*.so"))
        if len(modules) != 1:
            raise RuntimeError(f"expected one sbv module under {stage}/lib/python3*/, found {modules}")
        target = Path(self.get_ext_fullpath(ext.name))
        target.parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(modules[0], target)
        shutil.copy2(modules[0].parent / "sbv.pyi", target.parent / "sbv.pyi")
        # The library and the data, as wheel data under the prefix.
        groups = {}
        for f in sorted(stage.rglob("*")):
            rel = f.relative_to(stage)
            wanted = (rel.parts[0] == "share" or rel.parts[:2] == ("lib", "sbv") or
                      # the library once, under its SONAME (what the module needs)
                      (len(rel.parts) == 2 and rel.parts[0] == "lib" and re.fullmatch(r"libsbv\.so\.\d+\.\d+", rel.name)))
            if wanted and not f.is_dir():
                groups.setdefault(str(rel.parent), []).append(str(f))
        DATA_FILES.extend(sorted(groups.items()))


# With a build to reuse, setuptools' own scratch goes beside it, not into
# the source tree.
OPTIONS = {}
if os.environ.get("SBV_CMAKE_BUILD_DIR"):
    scratch = Path(os.environ["SBV_CMAKE_BUILD_DIR"]).resolve() / "wheel"
    OPTIONS = {"build": {"build_base": str(scratch / "build")}, "egg_info": {"egg_base": str(scratch)}}
    (scratch).mkdir(parents=True, exist_ok=True)

setup(
    version=VERSION,
    options=OPTIONS,
    ext_modules=[Extension("sbv", sources=[])],
    cmdclass={"build_ext": CMakeBuild},
    data_files=DATA_FILES,
    zip_safe=False,
)
