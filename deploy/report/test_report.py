#!/usr/bin/python3
"""toro_report's figures and report.html on a small recorded run (test/fixtures/report_wall_run).

    test_report.py TORO_REPORT FIXTURE_DIR WBC_CONFIG

Each case runs toro_report on a fresh copy of the fixture (the copy's logs/wbc.log names WBC_CONFIG,
the file the wbc would have logged) and checks what it wrote: every figure as a real PNG and SVG, the
phases and the eq. (22) limits drawn, report.html showing every summary key and every figure with relative
links only, summary.json's text from the C++ kept byte for byte, the balance-only case, and the clear
failure when the Python has no matplotlib or cannot be started.
"""
import json
import math
import os
import re
import shutil
import subprocess
import sys
import tempfile
import unittest
import xml.etree.ElementTree as ET

HERE = os.path.dirname(os.path.abspath(__file__))
TORO_REPORT, FIXTURE, WBC_CONFIG = (sys.argv[1:4] if len(sys.argv) >= 4 else (None, None, None))
STANDUP_FIGURES = ["fig6_com_wrench_x", "fig7_com_dcm_vrp", "fig8_cam", "fig9_waist_arms", "fig11_control",
                   "hand_forces"]
EVERY_RUN_FIGURES = ["com_dcm", "contact_forces", "torques_legs", "torques_arms", "torques_trunk",
                     "joint_positions", "com_error", "safe_reason"]
CXX_KEYS = ["run_dir", "processes", "deadline_misses", "recording", "safe_mode_ticks", "ground_truth", "fell",
            "com_initial", "com_final", "com_max_deviation_from_initial_m", "base_height_min_m", "controller",
            "qp_failures", "com_error_final_m", "com_error_max_m", "com_error_max_settled_m", "estimator",
            "timing", "cpu_us_per_tick_all"]


def flat_keys(value, prefix=""):
    """The dotted key of every leaf (report.html's table has one row per leaf)."""
    if isinstance(value, dict) and value:
        out = []
        for k, v in value.items():
            out += flat_keys(v, prefix + k + ".")
        return out
    return [prefix[:-1]]


class ReportTest(unittest.TestCase):
    def setUp(self):
        self.tmp = tempfile.mkdtemp(prefix="toro_report_test_")
        self.run_dir = os.path.join(self.tmp, "run")
        shutil.copytree(FIXTURE, self.run_dir)
        os.makedirs(os.path.join(self.run_dir, "logs"))
        with open(os.path.join(self.run_dir, "logs", "wbc.log"), "w") as f:
            f.write("2026-12-17T08:32:23.004Z wbc: passivity-based whole-body controller, config %s\n" % WBC_CONFIG)

    def tearDown(self):
        shutil.rmtree(self.tmp, ignore_errors=True)

    def report(self, python=None):
        env = dict(os.environ)
        env.pop("TORO_PYTHON", None)
        if python:
            env["TORO_PYTHON"] = python
        p = subprocess.run([TORO_REPORT, self.run_dir], env=env, capture_output=True, text=True, timeout=300)
        return p.returncode, p.stdout + p.stderr

    def path(self, *parts):
        return os.path.join(self.run_dir, *parts)

    def read(self, *parts):
        with open(self.path(*parts)) as f:
            return f.read()

    def no_matplotlib_python(self):
        """A python3 whose `import matplotlib` fails: Debian's, with a stand-in package first on the path."""
        stub = os.path.join(self.tmp, "stub")
        os.makedirs(os.path.join(stub, "matplotlib"))
        with open(os.path.join(stub, "matplotlib", "__init__.py"), "w") as f:
            f.write("raise ImportError('No module named matplotlib (test stand-in)')\n")
        python = os.path.join(self.tmp, "python3-without-matplotlib")
        with open(python, "w") as f:
            f.write('#!/bin/sh\nPYTHONPATH=%s exec %s "$@"\n' % (stub, sys.executable))
        os.chmod(python, 0o755)
        return python

    def check_figures(self, names):
        html = self.read("report.html")
        for name in names:
            png, svg = self.path("plots", name + ".png"), self.path("plots", name + ".svg")
            with open(png, "rb") as f:
                self.assertEqual(f.read(8), b"\x89PNG\r\n\x1a\n", png)
            self.assertGreater(os.path.getsize(png), 15000, png + " is (nearly) empty")
            root = ET.parse(svg).getroot()
            self.assertTrue(root.tag.endswith("svg"), svg)
            self.assertGreater(len(list(root.iter())), 100, svg + " has (nearly) nothing drawn")
            if name != "safe_reason":  # a clean run's safe reason is a flat 0, two vertices
                vertices = max(len(re.findall(r"[ML] ?-?[0-9.]+ -?[0-9.]+", e.get("d", "")))
                               for e in root.iter() if e.tag.endswith("path"))
                self.assertGreater(vertices, 30, svg + " has no recorded series drawn")
            self.assertIn('src="plots/%s.png"' % name, html)
            self.assertIn('href="plots/%s.svg"' % name, html)
        drawn = sorted(set(re.findall(r'src="plots/([^"]+)\.png"', html)))
        self.assertEqual(drawn, sorted(names), "report.html shows other figures than expected")
        # Self-contained: no external resources, only relative links.
        self.assertIsNone(re.search(r'(src|href)="(https?:|//|/)', html), "report.html links outside the run")
        return html

    def test_standup_run(self):
        rc, out = self.report()
        self.assertEqual(rc, 0, out)
        summary_text = self.read("summary.json")
        summary = json.loads(summary_text)
        for k in CXX_KEYS:
            self.assertIn(k, summary)
        block = summary["standup"]
        self.assertAlmostEqual(block["command_time_s"], 0.1, places=6)
        self.assertAlmostEqual(block["switch_time_s"], 0.32, places=6)
        html = self.check_figures(STANDUP_FIGURES + EVERY_RUN_FIGURES)
        for key in flat_keys(summary):
            self.assertIn(">%s<" % key, html, "summary key %s not in report.html's table" % key)
        self.assertIn(">%s<" % ("%.6g" % block["max_abs_wc_x_push_N"]), html)
        # The phases on the axes, the eq. (22) limits on the torques (SVG text is kept as text).
        fig7 = self.read("plots", "fig7_com_dcm_vrp.svg")
        for label in ("hold", "push", "rise", "standing", "switch (dcm_condition) 0.320 s", "hands detach"):
            self.assertIn(label, fig7)
        self.assertIn("(22)", self.read("plots", "torques_legs.svg"))
        self.assertIn("0.75 x the URDF effort", html)
        # summary.json: toro_report's text unchanged, the block appended (the C++ alone: no Python).
        os.remove(self.path("summary.json"))
        rc, out = self.report(python=os.path.join(self.tmp, "no-such-python3"))
        self.assertEqual(rc, 3, out)
        cxx_text = self.read("summary.json")
        self.assertTrue(summary_text.startswith(cxx_text.rstrip()[:-1].rstrip()), "the C++ summary changed")
        # The verdict entry point keeps working on the reported run and leaves summary.json as it was.
        with open(self.path("summary.json"), "w") as f:
            f.write(summary_text)
        p = subprocess.run([sys.executable, os.path.join(HERE, "standup_report.py"), self.run_dir, "--verdict"],
                           capture_output=True, text=True, timeout=120)
        self.assertEqual(p.returncode, 1, p.stdout + p.stderr)  # 1.3 s: too short to be held upright 3 s
        self.assertTrue(p.stdout.strip().splitlines()[-1].startswith("VERDICT: FAILED"), p.stdout)
        self.assertEqual(self.read("summary.json"), summary_text)

    def test_cpu_per_tick(self):
        """Each process's CPU per tick from its health file; the total only when every process has one."""
        health = self.path("health")
        names = sorted(f[:-5] for f in os.listdir(health) if f.endswith(".json"))
        rc, out = self.report()
        self.assertEqual(rc, 0, out)
        summary = json.loads(self.read("summary.json"))
        self.assertIsNone(summary["cpu_us_per_tick_all"], "the fixture's health files have no CPU figures")
        cpu = {}
        for i, name in enumerate(names):
            with open(os.path.join(health, name + ".json")) as f:
                h = json.load(f)
            h["cpu_us_per_tick"] = cpu[name] = 100.25 + 10 * i
            h["voluntary_switches_per_tick"] = 3.5 + i
            with open(os.path.join(health, name + ".json"), "w") as f:
                json.dump(h, f)
        rc, out = self.report()
        self.assertEqual(rc, 0, out)
        summary = json.loads(self.read("summary.json"))
        for i, name in enumerate(names):
            self.assertEqual(summary["processes"][name]["cpu_us_per_tick"], cpu[name])
            self.assertEqual(summary["processes"][name]["voluntary_switches_per_tick"], 3.5 + i)
        self.assertAlmostEqual(summary["cpu_us_per_tick_all"], sum(cpu.values()), places=6)

    def test_estimator_error_against_the_truth_of_its_tick(self):
        """summary.json "estimator": estimator.csv's estimate against bridge.csv's truth of the same tick."""
        def rows(name):
            with open(self.path("recording", name)) as f:
                lines = f.read().splitlines()
            header = lines[0].split(",")
            return header, [dict(zip(header, map(float, l.split(",")))) for l in lines[1:]]

        _, bridge = rows("bridge.csv")
        truth = {int(r["tick"]): r for r in bridge}
        header, est = rows("estimator.csv")
        errors = []
        for r in est:
            g = truth.get(int(r["tick"]))
            if r["valid"] == 0 or g is None:
                continue
            errors.append((math.dist([r["com_" + a] for a in "xyz"], [g["gt_com_" + a] for a in "xyz"]),
                           math.dist([r["com_v" + a] for a in "xyz"], [g["gt_com_v" + a] for a in "xyz"])))
        self.assertGreater(len(errors), 100)
        rc, out = self.report()
        self.assertEqual(rc, 0, out)
        block = json.loads(self.read("summary.json"))["estimator"]
        self.assertEqual(block["ticks_valid"], len(errors))
        self.assertAlmostEqual(block["com_error_max_m"], max(e[0] for e in errors), places=9)
        self.assertAlmostEqual(block["com_error_rms_m"], math.sqrt(sum(e[0] ** 2 for e in errors) / len(errors)),
                               places=9)
        self.assertAlmostEqual(block["com_velocity_error_max_mps"], max(e[1] for e in errors), places=9)
        self.assertGreater(block["com_error_max_m"], 1e-4, "a fixture whose estimate is its truth proves nothing")
        # Joined by tick, not by row: the same rows in reverse order give the same figures.
        with open(self.path("recording", "estimator.csv")) as f:
            lines = f.read().splitlines()
        with open(self.path("recording", "estimator.csv"), "w") as f:
            f.write("\n".join([lines[0]] + lines[:0:-1]) + "\n")
        rc, out = self.report()
        self.assertEqual(rc, 0, out)
        self.assertEqual(json.loads(self.read("summary.json"))["estimator"], block)

    def test_arrival_latency(self):
        """arrival_us percentiles over the fresh commands whose arrival is known; null without the column."""
        rc, out = self.report()
        self.assertEqual(rc, 0, out)
        self.assertIsNone(json.loads(self.read("summary.json"))["timing"]["arrival_us_p50"],
                          "the fixture's bridge_timing.csv predates arrival_us")
        timing = self.path("recording", "bridge_timing.csv")
        with open(timing) as f:
            lines = f.read().splitlines()
        header = lines[0].split(",")
        fresh = header.index("fresh_command")
        rows = [l.split(",") for l in lines[1:]]
        fresh_rows = [i for i, r in enumerate(rows) if float(r[fresh]) != 0]
        self.assertGreater(len(fresh_rows), 10)
        # Arrivals 1..n us on the fresh rows but one, which has none (-1); stale rows carry a decoy.
        unknown = fresh_rows[0]
        values = []
        for i, r in enumerate(rows):
            if i == unknown:
                r.append("-1")
            elif i in fresh_rows:
                values.append(float(len(values) + 1))
                r.append(repr(values[-1]))
            else:
                r.append("99999")
        with open(timing, "w") as f:
            f.write("\n".join([",".join(header + ["arrival_us"])] + [",".join(r) for r in rows]) + "\n")
        rc, out = self.report()
        self.assertEqual(rc, 0, out)
        t = json.loads(self.read("summary.json"))["timing"]
        n = len(values)
        self.assertEqual(t["arrival_us_p50"], float((n + 1) // 2))  # nearest rank: ceil(q n)
        self.assertEqual(t["arrival_us_p99"], float(-(-99 * n // 100)))

    def test_balance_only_run(self):
        for name in ("planner.csv", "cam.csv"):  # no planner: no phases, no stand-up figures
            os.remove(self.path("recording", name))
        rc, out = self.report()
        self.assertEqual(rc, 0, out)
        summary = json.loads(self.read("summary.json"))
        self.assertNotIn("standup", summary)
        html = self.check_figures(EVERY_RUN_FIGURES)
        for key in flat_keys(summary):
            self.assertIn(">%s<" % key, html)
        self.assertNotIn("switch", self.read("plots", "com_dcm.svg"))

    def test_without_matplotlib(self):
        rc, out = self.report(python=self.no_matplotlib_python())
        self.assertEqual(rc, 3, out)
        self.assertIn("no matplotlib (Debian package python3-matplotlib)", out)
        summary = json.loads(self.read("summary.json"))  # nothing recorded is lost
        self.assertIn("timing", summary)
        self.assertIn("standup", summary)  # numpy is there: the block is computed
        html = self.read("report.html")
        self.assertIn("figures not drawn", html)
        self.assertIn(">com_error_max_settled_m<", html)
        self.assertFalse(os.path.exists(self.path("plots", "fig6_com_wrench_x.png")))

    def test_python_missing(self):
        missing = os.path.join(self.tmp, "no-such-python3")
        rc, out = self.report(python=missing)
        self.assertEqual(rc, 3, out)
        self.assertIn("cannot run the plotting step: Python '%s' (TORO_PYTHON)" % missing, out)
        self.assertIn("timing", json.loads(self.read("summary.json")))


if __name__ == "__main__":
    if TORO_REPORT is None:
        print(__doc__)
        sys.exit(2)
    unittest.main(argv=sys.argv[:1] + sys.argv[4:], verbosity=2)
