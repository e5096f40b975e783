#!/usr/bin/python3
"""realtime_acceptance.py's verdicts on made-up runs (whose failure is whose), and its parsers on the lines
the programs print: wake_probe run for real (1 s, every wake-up over 1 us printed), the bridge's cycle clock
line from its format string.

  test_realtime_acceptance.py WAKE_PROBE_BINARY
"""
import os
import subprocess
import sys
import time
import unittest
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import realtime_acceptance as ra  # noqa: E402

WAKE_PROBE = None
CLOCK = 1000.0  # the bridge's cycle clock start, CLOCK_MONOTONIC s


def rows(n, missed=(), arrival=500.0):
    """n bridge_timing rows, 1 ms apart from wall_s 0, a fresh command each tick except `missed`."""
    return [{"tick": str(k), "wall_s": str(k * 1e-3), "fresh_command": "0" if k in missed else "1",
             "arrival_us": "-1" if k in missed else str(arrival)} for k in range(n)]


def stall(start_wall_s, ms, cpu=1):
    start = CLOCK + start_wall_s
    return {"cpu": cpu, "start": start, "end": start + ms * 1e-3, "late_ms": ms}


class Verdicts(unittest.TestCase):
    def test_a_clean_run_meets_every_criterion(self):
        out = ra.attribute(rows(10000), [], [], CLOCK)
        self.assertEqual(out["verdict"], "met")
        self.assertEqual(out["missed_ticks"], 0)
        self.assertEqual(out["arrival_us_p99"], 500.0)

    def test_a_trip_inside_a_long_stall_is_the_machines(self):
        # The watchdog trips at tick 5003, ~3 ms into a 6 ms stall of the chain's CPU that began at 5.000 s.
        out = ra.attribute(rows(10000, missed=range(5000, 5006)), list(range(5003, 10000)), [stall(5.0, 6.0)],
                           CLOCK)
        self.assertEqual(out["verdict"], "not met: the machine's stalls")
        self.assertEqual(out["first_safe_tick"], 5003)
        self.assertAlmostEqual(out["first_safe_stall"]["late_ms"], 6.0)
        self.assertEqual(out["missed_ticks_in_stalls"], 3, "missed ticks count up to the first safe tick")
        self.assertEqual(out["ticks"], 5003)

    def test_a_trip_just_after_a_stall_is_the_machines(self):
        # The chain needs about a millisecond to deliver again after a stall: a trip up to 3 periods after
        # its end counts (seen: a 1.9 ms stall ending at 5.002 s, the watchdog at tick 5004).
        out = ra.attribute(rows(10000, missed=range(5001, 5004)), [5004], [stall(5.0001, 1.9)], CLOCK)
        self.assertEqual(out["verdict"], "not met: the machine's stalls")
        late = ra.attribute(rows(10000, missed=range(5001, 5004)), [5009], [stall(5.0001, 1.9)], CLOCK)
        self.assertIsNone(late["first_safe_stall"], "5 ms after the stall: not the machine's")

    def test_only_the_chains_cpus_explain_a_watchdog_trip(self):
        # The bridge skips the cycles its own stalls miss: a stall of its CPU (0) cannot starve the watchdog.
        args = (rows(10000, missed=range(5000, 5006)), [5003], [stall(5.0, 6.0, cpu=0)], CLOCK)
        self.assertEqual(ra.attribute(*args, chain_cpus={1})["verdict"],
                         "not met: not explained by the machine's stalls")
        self.assertEqual(ra.attribute(*args, chain_cpus={0, 1})["verdict"], "not met: the machine's stalls")

    def test_the_safe_reason_decides_what_can_explain_a_trip(self):
        args = (rows(10000, missed=range(5000, 5006)), [5003], [stall(5.0, 6.0)], CLOCK)
        self.assertEqual(ra.attribute(*args, first_safe_reason=ra.SAFE_COMMAND_TIMEOUT)["verdict"],
                         "not met: the machine's stalls")
        # The 10 ms DDS deadline: a 6 ms stall is not enough, a 12 ms one is, on the bridge's CPU too.
        self.assertEqual(ra.attribute(*args, first_safe_reason=ra.SAFE_DEADLINE_MISSED)["verdict"],
                         "not met: not explained by the machine's stalls")
        long_stall = (rows(10000, missed=range(5000, 5012)), [5011], [stall(5.0, 12.0)], CLOCK)
        self.assertEqual(ra.attribute(*long_stall, first_safe_reason=ra.SAFE_DEADLINE_MISSED)["verdict"],
                         "not met: the machine's stalls")
        bridge_cpu = (rows(10000, missed=range(5000, 5012)), [5011], [stall(5.0, 12.0, cpu=0)], CLOCK)
        self.assertEqual(ra.attribute(*bridge_cpu, first_safe_reason=ra.SAFE_DEADLINE_MISSED,
                                      chain_cpus={1})["verdict"], "not met: the machine's stalls")
        # A malformed command (4) is never the machine's, whatever stalled.
        self.assertEqual(ra.attribute(*args, first_safe_reason=4)["verdict"],
                         "not met: not explained by the machine's stalls")

    def test_a_trip_without_a_stall_is_ours(self):
        out = ra.attribute(rows(10000, missed=range(5000, 5006)), list(range(5003, 10000)), [stall(2.0, 6.0)],
                           CLOCK)
        self.assertEqual(out["verdict"], "not met: not explained by the machine's stalls")
        self.assertIsNone(out["first_safe_stall"])

    def test_a_short_stall_does_not_explain_a_trip(self):
        # A 1 ms stall cannot starve a 3-tick watchdog: the trip stays unexplained.
        out = ra.attribute(rows(10000, missed=range(5000, 5006)), [5003], [stall(5.0, 1.0)], CLOCK)
        self.assertEqual(out["verdict"], "not met: not explained by the machine's stalls")

    def test_missed_ticks_are_the_machines_only_inside_its_stalls(self):
        inside = [k for s in range(1000, 9000, 1000) for k in range(s, s + 3)]  # 24 ticks, 0.24 %
        stalls = [stall(s * 1e-3, 3.0) for s in range(1000, 9000, 1000)]
        out = ra.attribute(rows(10000, missed=inside), [], stalls, CLOCK)
        self.assertEqual(out["verdict"], "not met: the machine's stalls")
        self.assertEqual(out["missed_ticks_in_stalls"], 24)
        ours = ra.attribute(rows(10000, missed=inside), [], [], CLOCK)
        self.assertEqual(ours["verdict"], "not met: not explained by the machine's stalls")
        self.assertAlmostEqual(ours["missed_fraction_outside_stalls"], 24 / 10000)

    def test_a_slow_chain_is_ours_whatever_the_machine_did(self):
        out = ra.attribute(rows(10000, arrival=1500.0), [], [stall(5.0, 6.0)], CLOCK)
        self.assertEqual(out["verdict"], "not met: not explained by the machine's stalls")
        self.assertFalse(out["met"]["latency"])

    def test_ticks_before_the_first_command_are_not_counted(self):
        out = ra.attribute(rows(10000, missed=range(0, 50)), [], [], CLOCK)
        self.assertEqual(out["ticks"], 9950)
        self.assertEqual(out["verdict"], "met")


class Parsers(unittest.TestCase):
    def test_wake_probes_own_lines(self):
        cpu = min(os.sched_getaffinity(0))
        before = time.monotonic()
        p = subprocess.run([WAKE_PROBE, "--cpu", str(cpu), "--seconds", "1", "--threshold-us", "1"],
                           capture_output=True, text=True, timeout=30)
        after = time.monotonic()
        if p.returncode == 3:
            self.skipTest("SCHED_FIFO refused here: " + p.stderr.strip())
        self.assertEqual(p.returncode, 0, p.stderr)
        stalls = ra.parse_stalls(p.stdout)
        self.assertGreater(len(stalls), 100, p.stdout[:500])  # every wake-up of 1000 is over 1 us late
        for s in stalls:
            self.assertEqual(s["cpu"], cpu)
            self.assertGreater(s["late_ms"], 0)
            # The stamps are CLOCK_MONOTONIC (Python's time.monotonic), taken while the probe ran.
            self.assertTrue(before <= s["end"] <= after, (before, s["end"], after))
        ends = [s["end"] for s in stalls]
        self.assertEqual(ends, sorted(ends))
        self.assertLess(ends[-1] - ends[0], 2.0)

    def test_the_bridges_cycle_clock_line(self):
        source = (HERE.parents[1] / "common" / "bridge" / "src" / "bridge_node.cpp").read_text()
        fmt = "%s: cycle clock starts at CLOCK_MONOTONIC %.6f s (bridge_timing.csv wall_s = 0)\\n"
        self.assertIn(fmt, source, "the bridge's line changed: change realtime_acceptance.py's CLOCK_LINE too")
        line = "2026-12-18T19:30:00.000Z " + fmt.replace("\\n", "") % ("sim_bridge", 1234.567891)
        self.assertAlmostEqual(ra.cycle_clock_start("x\n" + line + "\ny\n"), 1234.567891)
        self.assertIsNone(ra.cycle_clock_start("sim_bridge: Bullet world\n"))


if __name__ == "__main__":
    WAKE_PROBE = sys.argv.pop(1)
    unittest.main()
