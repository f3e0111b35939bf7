"""`import sbv` against the sbv executable (ctest python.module).

The module and the command line run the same library code, so what they
produce must be the same bits: every bundled scene's reference and every
method's render, and every real model's (scenes/real) reference and
render, equal the CLI's EXRs exactly, check() and validate() give
the statistics and verdicts of `sbv check` and `sbv validate`, and errors
carry the CLI's location text. Negative controls: a planar candidate must
fail the check, a scene with a dangling mesh index must raise.

Usage: test_module.py SBV_BINARY SOURCE_DIR OUT_DIR  (PYTHONPATH: the module)
"""
import gc
import json
import os
import subprocess
import sys
import unittest

import numpy as np

import sbv

SBV, SRC, OUT = sys.argv[1], sys.argv[2], sys.argv[3]
SCENES = ["single-sphere", "ground-clip", "duck-smoke", "explosion", "flythrough"]
SIZE = (96, 64)
TIME = 0.25  # inside every animation, ignored by static scenes


def scene_file(name):
    return os.path.join(SRC, "scenes", name, name + ".gltf")


def cli(*args, ok=(0,)):
    """Runs the sbv executable; returns (exit code, stdout, stderr)."""
    p = subprocess.run([SBV, "--quiet", *args], capture_output=True, text=True)
    if p.returncode not in ok:
        raise AssertionError(f"sbv {' '.join(args)} exited {p.returncode}: {p.stderr}")
    return p.returncode, p.stdout, p.stderr


def out_dir(*parts):
    d = os.path.join(OUT, *parts)
    os.makedirs(d, exist_ok=True)
    return d


def size_option():
    return f"{SIZE[0]}x{SIZE[1]}"


class Arrays(unittest.TestCase):
    def assert_same_bits(self, mine, exr_path):
        theirs = sbv.read_image(exr_path)
        self.assertEqual(sorted(mine.channels), sorted(theirs.channels), exr_path)
        self.assertEqual((mine.width, mine.height), (theirs.width, theirs.height))
        for c in mine.channels:
            a, b = mine[c], theirs[c]
            self.assertEqual(a.dtype, np.float32)
            # Bit for bit (NaN included): compare the raw words.
            same = np.ascontiguousarray(a).view(np.uint32) == np.ascontiguousarray(b).view(np.uint32)
            self.assertTrue(same.all(), f"{exr_path} channel {c}: {int((~same).sum())} pixels differ")

    def test_reference_equals_the_cli_on_every_scene(self):
        for name in SCENES:
            with self.subTest(scene=name):
                d = out_dir("reference", name)
                cli("reference", scene_file(name), "--size", size_option(), "--time", str(TIME), "--out", d)
                ref = sbv.reference(sbv.load(scene_file(name)), size=SIZE, time=TIME)
                self.assertGreater(float(np.asarray(ref[ "A"]).max()), 0.0, "every bundled scene shows particles")
                self.assert_same_bits(ref, os.path.join(d, "reference.exr"))
        # The comparison can fail: the explosion at another time differs.
        with self.assertRaises(AssertionError):
            self.assert_same_bits(sbv.reference(sbv.load(scene_file("explosion")), size=SIZE, time=0.0),
                                  os.path.join(OUT, "reference", "explosion", "reference.exr"))

    def test_reference_and_render_equal_the_cli_on_every_real_model(self):
        real = os.path.join(SRC, "scenes", "real")
        files = sorted(os.path.join(root, f) for root, _, names in os.walk(real) for f in names if f.endswith((".gltf", ".glb")))
        self.assertGreaterEqual(len(files), 10)
        if os.environ.get("SBV_SANITIZED") == "1":
            files = files[::4]  # under the sanitizers a quarter of them; the Release run takes every one
        for path in files:
            with self.subTest(model=os.path.relpath(path, real)):
                d = out_dir("real", os.path.relpath(path, real).replace(os.sep, "_"))
                cli("reference", path, "--size", "48x32", "--out", d + "/ref")
                cli("render", path, "--size", "48x32", "--out", d + "/render")
                scene = sbv.load(path)
                ref = sbv.reference(scene, size=(48, 32))
                self.assertTrue(np.isfinite(ref["distance"]).any(), "the model is in view")
                self.assert_same_bits(ref, os.path.join(d, "ref", "reference.exr"))
                self.assert_same_bits(sbv.render(scene, size=(48, 32)), os.path.join(d, "render", "render.exr"))

    def test_every_method_renders_as_the_cli_on_every_scene(self):
        for name in SCENES:
            scene = sbv.load(scene_file(name))
            for method in sbv.methods:
                with self.subTest(scene=name, method=method):
                    d = out_dir("render", name, method)
                    cli("render", scene_file(name), "--method", method, "--size", size_option(), "--time", str(TIME), "--out", d)
                    img = sbv.render(scene, method=method, size=SIZE, time=TIME)
                    self.assert_same_bits(img, os.path.join(d, "render.exr"))

    def test_renderer_options_as_the_cli(self):
        d = out_dir("render", "options")
        cli("render", scene_file("explosion"), "--particle-scale", "4", "--upsample", "nearest-depth", "--target-storage", "8bit",
            "--distance-storage", "float16", "--layers", "separate", "--size", size_option(), "--time", "1", "--out", d)
        img = sbv.render(sbv.load(scene_file("explosion")), particle_scale=4, upsample="nearest-depth", target_storage="8bit",
                         distance_storage="float16", layers="separate", size=SIZE, time=1.0)
        self.assert_same_bits(img, os.path.join(d, "render.exr"))

    def test_arrays_share_the_image_and_outlive_it(self):
        img = sbv.reference(sbv.load(scene_file("single-sphere")), size=(32, 32))
        whole, alpha = img.array, img["A"]
        self.assertEqual(whole.shape, (32, 32, len(img.channels)))
        self.assertTrue(np.shares_memory(whole, alpha))
        self.assertTrue(np.shares_memory(np.asarray(img), whole))
        a = img.channels.index("A")
        whole[16, 16, a] = 7.0
        self.assertEqual(alpha[16, 16], 7.0)
        expected = alpha.copy()
        del img, whole
        gc.collect()
        np.testing.assert_array_equal(alpha, expected)  # the view keeps the pixels alive

    def test_an_image_from_an_array_round_trips_through_an_exr(self):
        rgba = np.random.default_rng(1).random((8, 12, 4), dtype=np.float32)
        img = sbv.Image(rgba, ["R", "G", "B", "A"])
        path = os.path.join(out_dir("roundtrip"), "rgba.exr")
        sbv.write_exr(path, img)
        back = sbv.read_image(path)
        for i, c in enumerate("RGBA"):
            np.testing.assert_array_equal(back[c], rgba[:, :, i])
        with self.assertRaises(ValueError):
            sbv.Image(rgba, ["R", "G", "B"])


def pixel_stats(results, method):
    return [f["pixel"] for f in results["results"][method]["frames"]]


def verdicts(results):
    return [(g["metric"], g["method"], g["status"], g.get("value")) for g in results["gates"]]


class Results(unittest.TestCase):
    def test_check_gives_the_cli_statistics_and_verdict(self):
        scene = sbv.load(scene_file("ground-clip"))
        for method, passes in (("spherical-exact", True), ("planar", False)):
            with self.subTest(candidate=method):
                d = out_dir("check", method)
                cli("render", scene_file("ground-clip"), "--method", method, "--size", "64x64", "--out", d)
                candidate = os.path.join(d, "render.exr")
                checked = out_dir("check", method + "-checked")
                rc, _, _ = cli("check", scene_file("ground-clip"), "--candidate", candidate, "--out", checked, ok=(0, 2))
                theirs = json.load(open(os.path.join(checked, "results.json")))
                mine = sbv.check(scene, candidate, images=True)
                self.assertEqual(mine["pass"], passes)  # the planar seam must fail the default gates
                self.assertEqual(rc == 0, mine["pass"])
                self.assertEqual(pixel_stats(mine, "candidate"), pixel_stats(theirs, "candidate"))
                self.assertEqual(verdicts(mine), verdicts(theirs))
                self.assertEqual(mine["images"]["candidate"].width, 64)

    def test_a_candidate_of_another_aspect_is_a_size_error(self):
        d = out_dir("check", "aspect")
        cli("render", scene_file("ground-clip"), "--size", "96x64", "--out", d)
        candidate = os.path.join(d, "render.exr")
        _, _, err = cli("check", scene_file("ground-clip"), "--candidate", candidate, "--out", out_dir("check", "aspect-checked"), ok=(3,))
        with self.assertRaises(sbv.Error) as caught:
            sbv.check(sbv.load(scene_file("ground-clip")), candidate)
        self.assertEqual(caught.exception.kind, "size")
        self.assertEqual(err.strip(), "sbv: error: " + str(caught.exception))

    def test_validate_gives_the_cli_statistics_verdict_and_renders(self):
        name, size = "ground-clip", (128, 128)
        thresholds = os.path.join(SRC, "scenes", name, "thresholds.json")
        d = out_dir("validate")
        rc, _, _ = cli("validate", scene_file(name), "--size", "128x128", "--methods", "spherical,planar", "--metrics", "pixel,fragment",
                       "--thresholds", thresholds, "--out", d, ok=(0, 1, 2))
        theirs = json.load(open(os.path.join(d, "results.json")))
        mine = sbv.validate(sbv.load(scene_file(name)), methods=["spherical", "planar"], metrics=["pixel", "fragment"], size=size,
                            thresholds=thresholds, images=True)
        for method in ("spherical", "planar"):
            self.assertEqual(pixel_stats(mine, method), pixel_stats(theirs, method))
            self.assertEqual(mine["results"][method]["frames"][0]["fragment"], theirs["results"][method]["frames"][0]["fragment"])
        self.assertEqual(verdicts(mine), verdicts(theirs))
        self.assertEqual(mine["gate_summary"], theirs["gate_summary"])
        self.assertEqual(rc == 2, not mine["pass"])
        self.assertTrue(any(g["status"] == "failed" for g in mine["gates"]), "planar fails a ground-clip gate")
        Arrays.assert_same_bits(self, mine["images"]["spherical"]["render"], os.path.join(d, "spherical", "render.exr"))
        Arrays.assert_same_bits(self, mine["images"]["reference"], os.path.join(d, "reference.exr"))


class Errors(unittest.TestCase):
    def cli_error(self, *args):
        rc, _, err = cli(*args, ok=(4,))
        return err.strip()

    def test_a_bad_scene_raises_with_its_json_pointer(self):
        bad = os.path.join(out_dir("errors"), "bad.gltf")
        with open(bad, "w") as f:
            f.write('{"asset": {"version": "2.0"}, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 7}]}')
        with self.assertRaises(sbv.Error) as caught:
            sbv.load(bad)
        e = caught.exception
        self.assertIsInstance(e, ValueError)
        self.assertEqual((e.file, e.pointer, e.kind), (bad, "/nodes/0/mesh", "input"))
        self.assertEqual(self.cli_error("info", bad), "sbv: error: " + str(e))

    def test_every_reliability_case_raises_what_the_cli_prints(self):
        cases = os.path.join(SRC, "tests", "data", "hostile")
        files = sorted(f for f in os.listdir(cases) if f.endswith((".gltf", ".glb"))) if os.path.isdir(cases) else []
        for f in files:
            path = os.path.join(cases, f)
            rc = subprocess.run([SBV, "--quiet", "info", path], capture_output=True, text=True)
            if rc.returncode != 4:
                continue  # a file sbv reads (with what it ignored)
            with self.subTest(file=f), self.assertRaises(sbv.Error) as caught:
                sbv.load(path)
            self.assertEqual(rc.stderr.strip().splitlines()[-1], "sbv: error: " + str(caught.exception))

    def test_bad_options_name_the_option(self):
        scene = sbv.load(scene_file("single-sphere"))
        for call, pointer in ((lambda: sbv.render(scene, method="nope"), "method"),
                              (lambda: sbv.render(scene, upsample="cubic"), "upsample"),
                              (lambda: sbv.render(scene, particle_scale=3, size=(8, 8)), "particle_scale"),
                              (lambda: sbv.reference(scene, spp=0), "spp"),
                              (lambda: sbv.reference(scene, density="fog"), "density"),
                              (lambda: sbv.reference(scene, camera="nope"), None),
                              (lambda: sbv.validate(scene, metrics=["nope"]), "metrics")):
            with self.assertRaises(sbv.Error) as caught:
                call()
            if pointer is not None:
                self.assertEqual(caught.exception.pointer, pointer, str(caught.exception))
        self.assertEqual(self.cli_error("render", scene_file("single-sphere"), "--method", "nope", "--out", out_dir("errors", "render")),
                         "sbv: error: --" + str(self._raised(lambda: sbv.render(scene, method="nope"))))

    def test_the_clis_limits_hold_with_its_messages(self):
        scene = sbv.load(scene_file("single-sphere"))
        for call, pointer, words in (
                (lambda: sbv.reference(scene, time=float("nan"), size=(8, 8)), "time", "expected a finite number, got nan"),
                (lambda: sbv.render(scene, time=float("inf"), size=(8, 8)), "time", "expected a finite number, got inf"),
                (lambda: sbv.validate(scene, times=[0.0, float("nan")], size=(8, 8)), "times", "expected a finite number"),
                (lambda: sbv.validate(scene, times=[0.0] * 100001, size=(8, 8)), "times", "more than 100000 frames"),
                (lambda: sbv.validate(scene, size=(16384, 16384)), "size", "needs about")):
            with self.subTest(pointer=pointer, words=words), self.assertRaises(sbv.Error) as caught:
                call()
            self.assertEqual(caught.exception.pointer, pointer, str(caught.exception))
            self.assertIn(words, str(caught.exception))
        # A thresholds file nested 100k deep (it crashed the module): a located error.
        deep = os.path.join(out_dir("limits"), "deep.json")
        with open(deep, "w") as f:
            f.write('{"run": {"size": ' + "[" * 100000 + "]" * 100000 + '}, "thresholds": []}')
        with self.assertRaises(sbv.Error) as caught:
            sbv.validate(scene, thresholds=deep, size=(8, 8), methods=["planar"], metrics=["pixel"])
        self.assertIn("nests deeper than sbv's limit of 128 levels", str(caught.exception))
        self.assertEqual(caught.exception.file, deep)
        # The control: a finite time within the limits renders.
        self.assertEqual(sbv.reference(scene, time=0.5, size=(8, 8)).width, 8)

    def _raised(self, call):
        try:
            call()
        except sbv.Error as e:
            return e
        self.fail("no sbv.Error")


if __name__ == "__main__":
    unittest.main(argv=[sys.argv[0], "-v"])
