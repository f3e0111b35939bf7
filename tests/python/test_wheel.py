"""python.wheel: `pip install src/python` in a fresh venv (Debian's
python3 -m venv, offline, no build isolation: setuptools from the
system) builds a wheel that imports and works with nothing of the build
tree: the module from the venv's site-packages, libsbv.so from its lib/,
the image module from lib/sbv, the bundled scenes from share/sbv. The
control: with the venv's libsbv.so removed the import must fail, so the
build tree's library cannot be what made it work.

Usage: test_wheel.py SOURCE_DIR CMAKE_BUILD_DIR SCRATCH
"""
import os
import shutil
import subprocess
import sys
from pathlib import Path

src, build, scratch = (Path(a).resolve() for a in sys.argv[1:4])
shutil.rmtree(scratch, ignore_errors=True)
scratch.mkdir(parents=True)
venv = scratch / "venv"
env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "LD_PRELOAD", "SBV_DATA_DIR", "SBV_OIIO_MODULE")}
subprocess.check_call([sys.executable, "-m", "venv", "--system-site-packages", str(venv)], env=env)
py = venv / "bin" / "python"
subprocess.check_call([str(py), "-m", "pip", "install", "--no-build-isolation", "--no-index", "--no-deps", "-q", str(src / "src" / "python")],
                      env=dict(env, SBV_CMAKE_BUILD_DIR=str(build)), cwd=scratch)

code = r"""
import os, sys, sbv
site = [p for p in sys.path if p.endswith('-packages') and p.startswith(sys.prefix)]
assert os.path.dirname(sbv.__file__) in site, sbv.__file__
assert sbv.data_dir() == os.path.join(sys.prefix, 'share', 'sbv'), sbv.data_dir()
s = sbv.load(sbv.bundled_scene('single-sphere'))
r = sbv.reference(s, size=(16, 16))
sbv.write_exr(os.path.join(sys.argv[1], 'wheel.exr'), r)
assert sbv.image_module_path() == os.path.join(sys.prefix, 'lib', 'sbv', 'libsbv_oiio.so'), sbv.image_module_path()
res = sbv.check(s, {'A': r['A']})
assert res['pass'], res['gate_summary']
print('wheel ok', sbv.__version__, sbv.__file__)
"""
out = subprocess.run([str(py), "-c", code, str(scratch)], env=env, cwd=scratch, capture_output=True, text=True)
print(out.stdout + out.stderr)
if out.returncode != 0:
    sys.exit("the wheel's module does not work from the venv")
stubs = list((venv / "lib").glob("python3*/site-packages/sbv.pyi"))
if not stubs:
    sys.exit("the wheel has no sbv.pyi")

# The control: without the venv's own library the module must not load.
libs = list((venv / "lib").glob("libsbv.so.*"))
if len(libs) != 1:
    sys.exit(f"expected the wheel's libsbv.so in {venv}/lib, found {libs}")
libs[0].unlink()
out = subprocess.run([str(py), "-c", "import sbv"], env=env, cwd=scratch, capture_output=True, text=True)
if out.returncode == 0:
    sys.exit("the control imported sbv without the venv's libsbv.so: the test cannot tell the wheel from the build tree")
print("control: without the venv's libsbv.so: " + out.stderr.strip().splitlines()[-1])
