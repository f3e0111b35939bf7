#!/usr/bin/env python3
"""The sweep workflow end to end (ctest sweep.snakemake): report/sweep's
Snakefile on a tiny sweep (two scenes, two methods, five frames in three
shards) with --cores 2, then

* each scene's merged results equal an unsharded `sbv validate` of the
  same frames (same_results.py: every value but timings, bit for bit);
* the reference cache: every frame and warm-up frame is looked up once,
  each frame rendered at least once; after a scene's outputs are deleted,
  the rerun renders no reference (misses = 0);
* a rerun with nothing changed does nothing;
* after one scene's camera is edited, exactly that scene's shards and
  merge (and the index) would run again, none of the other scene's;
* negative control: one scene's merge against the other's whole run differs.

With --slurm (ctest sweep.slurm): the same sweep through Snakemake's Slurm
executor and report/sweep/profiles/slurm, on a one-node Slurm this script
starts (tests/sweep/local_slurm.sh; needs root) and stops again; every shard
must have run as an sbatch job. Exit 77 (skipped, with the reason and the
daemons' logs) where that Slurm cannot start.

usage: check_sweep.py [--slurm] SBV SOURCE_DIR WORK_DIR"""
import glob
import json
import os
import shutil
import subprocess
import sys
import tempfile

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from same_results import first_difference  # noqa: E402

FRAMES = "1.5:1.58:0.02"  # 5 frames
SIZE = "32x32"


def run(cmd, **kw):
    print("+", " ".join(cmd), flush=True)
    return subprocess.run(cmd, check=True, **kw)


def shard_cache_counts(work, scene):
    hits = misses = 0
    for log in glob.glob(f"{work}/sweep/logs/{scene}/default/shard-*.log.json"):
        with open(log) as f:
            c = json.load(f)["reference_cache"]
        hits += c["hits"]
        misses += c["misses"]
    return hits, misses


def tiny_config(sbv, src, work):
    # Copies of the scenes, which the test edits.
    scenes = {}
    for s in ("flythrough", "explosion"):
        shutil.copytree(f"{src}/scenes/{s}", f"{work}/scenes/{s}")
        scenes[s] = f"{work}/scenes/{s}/{s}.gltf"
    config = {"sbv": sbv, "out": "sweep", "scenes": scenes, "methods": ["spherical", "planar"],
              "metrics": ["pixel", "clipping", "popping"], "size": SIZE, "frames": FRAMES, "shards": 3, "options": {}}
    cfg = f"{work}/config.json"  # JSON is YAML
    with open(cfg, "w") as f:
        json.dump(config, f)
    return scenes, cfg


def compare_with_whole(sbv, work, scenes):
    failures = []
    for name, path in scenes.items():
        whole = f"{work}/whole/{name}"
        run([sbv, "validate", path, "--size", SIZE, "--frames", FRAMES, "--methods", "spherical,planar",
             "--metrics", "pixel,clipping,popping", "--out", whole], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        with open(f"{whole}/results.json") as f:
            w = json.load(f)
        with open(f"{work}/sweep/{name}/default/merged/results.json") as f:
            m = json.load(f)
        d = first_difference(m, w)
        print(f"{name}: merged against unsharded: {d or 'same'}")
        if d:
            failures.append(f"{name}: merged shards differ from the unsharded run at {d}")
        # The pictures of one frame that a shard holds (worst popping pair,
        # worst alpha frame) must be the unsharded run's, byte for byte; the
        # control: some shard's picture of the same name differs, so the
        # comparison can tell a wrong shard's copy from the right one.
        merged_dir = f"{work}/sweep/{name}/default/merged"
        shard_dirs = sorted(glob.glob(f"{work}/sweep/{name}/default/shards/*"))
        same, told = 0, 0
        for method, res in m["results"].items():
            for group in ("popping", "pixel"):
                for rel in res.get(group, {}).get("pictures", {}).values():
                    got, want = open(f"{merged_dir}/{rel}", "rb").read(), open(f"{whole}/{rel}", "rb").read()
                    same += got == want
                    if got != want:
                        failures.append(f"{name}: merged {rel} is not the unsharded run's")
                    told += any(os.path.isfile(f"{d}/{rel}") and open(f"{d}/{rel}", "rb").read() != want for d in shard_dirs)
        print(f"{name}: {same} held pictures equal the unsharded run's; {told} differ in some shard")
        if same == 0 or told == 0:
            failures.append(f"{name}: {same} held pictures compared, {told} distinguishable from a wrong shard's: the check is not live")
    return failures


def slurm_sweep(sbv, src, work) -> int:
    if os.geteuid() != 0 or not shutil.which("slurmctld") or not shutil.which("munged"):
        print("skipped: needs root, slurm-wlm and munge (cmake/install-deps.sh installs them)")
        return 77
    scenes, cfg = tiny_config(sbv, src, work)
    helper = f"{src}/tests/sweep/local_slurm.sh"
    # A short path: munge's socket path must fit a Unix socket address.
    state = tempfile.mkdtemp(prefix="sbv-slurm-", dir="/tmp")
    conf = subprocess.run(["sh", helper, "start", state], capture_output=True, text=True)
    if conf.returncode != 0:  # the machine cannot host a Slurm: say why, skip
        print("skipped: the local Slurm did not start:\n" + conf.stdout + conf.stderr)
        for log in ("munged.log", "slurmctld.log", "slurmd.log"):
            if os.path.isfile(f"{state}/{log}"):
                print(f"--- {log}\n" + open(f"{state}/{log}").read()[-3000:])
        subprocess.run(["sh", helper, "stop", state])
        shutil.rmtree(state, ignore_errors=True)
        return 77
    env = dict(os.environ, SLURM_CONF=conf.stdout.strip().splitlines()[-1])
    env.pop("USER", None)  # the workflow must not need it
    try:
        run(["snakemake", "--snakefile", f"{src}/report/sweep/Snakefile", "--configfile", cfg, "--directory", work,
             "--profile", f"{src}/report/sweep/profiles/slurm", "--quiet"], env=env)
    finally:
        subprocess.run(["sh", helper, "stop", state])
        shutil.rmtree(state, ignore_errors=True)
    failures = compare_with_whole(sbv, work, scenes)
    logs = glob.glob(f"{work}/.snakemake/slurm_logs/rule_shard/**/*.log", recursive=True)
    print(f"{len(logs)} shard jobs ran through sbatch")
    if len(logs) < 6:
        failures.append(f"{len(logs)} Slurm job logs of rule shard, expected 6 (3 shards x 2 scenes)")
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


def main() -> int:
    args = sys.argv[1:]
    slurm = args[:1] == ["--slurm"]
    if slurm:
        args = args[1:]
    sbv, src, work = (os.path.abspath(p) for p in args[:3])
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    if slurm:
        return slurm_sweep(sbv, src, work)
    scenes, cfg = tiny_config(sbv, src, work)
    snake = ["snakemake", "--snakefile", f"{src}/report/sweep/Snakefile", "--configfile", cfg, "--directory", work, "--cores", "2"]
    run(snake + ["--quiet"])
    failures = []
    for name in scenes:
        hits, misses = shard_cache_counts(work, name)
        print(f"{name}: reference cache {hits} hits, {misses} misses")
        # 5 frames in shards of 2, 2 and 1, the last two with one warm-up
        # frame each: 7 lookups. Each frame is rendered at least once; two
        # shards running at once may both render a frame both need.
        if hits + misses != 7:
            failures.append(f"{name}: {hits + misses} reference lookups, expected 7 (5 frames, 2 warm-up frames)")
        if not 5 <= misses <= 7:
            failures.append(f"{name}: {misses} reference frames rendered, expected 5 to 7")
        if not os.path.isfile(f"{work}/sweep/{name}/default/merged/report.html"):
            failures.append(f"{name}: no merged report.html")
    failures += compare_with_whole(sbv, work, scenes)
    # Negative control: the comparison tells two different runs apart.
    with open(f"{work}/sweep/flythrough/default/merged/results.json") as f, open(f"{work}/whole/explosion/results.json") as g:
        if first_difference(json.load(f), json.load(g)) is None:
            failures.append("negative control: flythrough's merge compared equal to explosion's run")
    index = open(f"{work}/sweep/index.html").read()
    for name in scenes:
        if f"{name}/default/merged/report.html" not in index:
            failures.append(f"index.html does not link {name}'s report")
    # Nothing changed: nothing to do.
    dry = subprocess.run(snake + ["--dry-run"], capture_output=True, text=True)
    if "Nothing to be done" not in dry.stdout + dry.stderr:
        failures.append("a rerun with nothing changed would run jobs:\n" + dry.stdout[-2000:])
    # One scene edited (its camera's yfov): exactly its jobs are out of date.
    with open(scenes["flythrough"]) as f:
        doc = json.load(f)
    doc["cameras"][0]["perspective"]["yfov"] *= 1.01
    with open(scenes["flythrough"], "w") as f:
        json.dump(doc, f)
    dry = subprocess.run(snake + ["--dry-run"], capture_output=True, text=True).stdout
    jobs = {}
    for line in dry.splitlines():
        if line.strip().startswith("wildcards:"):
            scene = line.split("scene=")[1].split(",")[0] if "scene=" in line else ""
            jobs[scene] = jobs.get(scene, 0) + 1
    print(f"after editing flythrough's yfov, jobs to run per scene: {jobs}")
    if jobs.get("flythrough") != 4 or jobs.get("explosion"):
        failures.append(f"after editing flythrough, expected its 3 shards and its merge to rerun and nothing of explosion: {jobs}")
    run(snake + ["--quiet"])
    # The scene's outputs gone: rerun, and every reference comes from the cache.
    shutil.rmtree(f"{work}/sweep/explosion")
    os.remove(f"{work}/sweep/index.html")
    run(snake + ["--quiet"])
    hits, misses = shard_cache_counts(work, "explosion")
    print(f"explosion, rerun: reference cache {hits} hits, {misses} misses")
    if misses != 0:
        failures.append(f"rerun: {misses} reference frames rendered again, expected 0 (all in the cache)")
    for f in failures:
        print("FAIL:", f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
