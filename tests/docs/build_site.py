"""docs.site: `mkdocs build --strict` of the site (.mkdocs.yml): a broken
link, a missing page or a page left out of the navigation fails it. With
--control the site is built from a copy whose index links a page that
does not exist, which must fail.

Usage: build_site.py SOURCE SITE_DIR [--control]
"""
import shutil
import subprocess
import sys
from pathlib import Path

src, site = Path(sys.argv[1]).resolve(), Path(sys.argv[2]).resolve()
config = src / ".mkdocs.yml"
if "--control" in sys.argv:
    copy = site.parent / (site.name + "-src")
    shutil.rmtree(copy, ignore_errors=True)
    shutil.copytree(src / "docs", copy / "docs")
    shutil.copy(config, copy / ".mkdocs.yml")
    with open(copy / "docs" / "index.md", "a") as f:
        f.write("\nSee [a page that is not there](no-such-page.md).\n")
    config = copy / ".mkdocs.yml"
r = subprocess.run(["mkdocs", "build", "--strict", "-f", str(config), "-d", str(site)], capture_output=True, text=True)
print(r.stdout + r.stderr)
if r.returncode == 0:
    pages = len(list(site.rglob("index.html")))
    print(f"built {pages} pages into {site}")
sys.exit(r.returncode)
