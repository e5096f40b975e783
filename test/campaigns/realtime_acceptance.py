#!/usr/bin/python3
"""Can this machine run the stack at 1 kHz with the production supervision? The acceptance run of issue 13,
with the machine's own stalls measured beside it, so that a failure says whose it is.

  realtime_acceptance.py [--bin-dir DIR] [--seconds 60] [--scenario stand] [--run-dir DIR] [--domain D]
                         [--probe-priority 95] [--probe-threshold-us 300] [--trip-stall-ms 1.5] [--damon-off]
                         [--set KEY=VALUE ...]
  realtime_acceptance.py --analyze --run-dir DIR       (attribute a run made by it again)

What it runs, at once:
  * `wake_probe` (test/bench) on every CPU this process may use, at SCHED_FIFO --probe-priority (above
    every thread of the stack, FIFO 80): each wake-up more than --probe-threshold-us (300) late is a stall
    of the machine (hypervisor, kernel) that no scheduling of the stack can hide;
  * the standing demo in realtime mode with the production supervision, as shipped: `toro_launch --mode
    realtime --set realtime_scheduling=on`, the shipped QoS file (10 ms DDS deadline) and the bridge's
    3-tick command watchdog. --set passes launcher variables (e.g. bridge_cpus=, chain_cpus=); one that
    relaxes the supervision (realtime_max_lag, qos_file) is refused: that would not be this check;
  * then toro_report on the run folder.

The criteria (issue 13): 0 safe-mode ticks, ticks without a fresh command <= 0.1 %, state -> torque
latency p99 <= 1 ms (bridge_timing.csv's arrival_us: the state's publication to the command's delivery);
the last two over the ticks from the first command to the first safe-mode tick, if any (after it the
robot is on joint damping and falls). Each failure is set beside the probes' stalls on CLOCK_MONOTONIC (the bridge logs where
its cycle clock, bridge_timing.csv's wall_s, starts): the first safe-mode tick is the platform's when it
falls within (or up to 3 periods after) a stall of at least --trip-stall-ms (1.5) of some CPU: the watchdog
trips after three cycles without a command, and after a stall the chain needs about a millisecond more to
deliver again (measured: a 1.9 ms stall of the chain's CPU, the first command 1.8 ms after its end); a
tick without a fresh command is the platform's when it falls within a stall (widened by one period each
side). Written to <run_dir>/acceptance.json with what of the machine bears on it (kernel, preemption
model, the kernel's DAMON monitors) and printed. --damon-off stops the DAMON monitors that are on for the
run (and starts them again after): on this VM, kdamond's sampling every 500 ms was most of the ticks
without a fresh command (test/bench/PROFILE.md).

Exit code: 0 every criterion met; 1 not met, and not all of it explained by the machine's stalls (ours to
find); 3 not met, every failure inside a stall of the machine (the platform); 2 bad arguments or a run that
did not produce its recordings.
"""
import argparse
import csv
import json
import os
import re
import signal
import time
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
RELAXING_KEYS = ("realtime_max_lag", "qos_file")
PROBE_LINE = re.compile(r"cpu (\d+) \S+ mono ([0-9.]+) late (\d+) us")
CLOCK_LINE = re.compile(r"cycle clock starts at CLOCK_MONOTONIC ([0-9.]+) s")
PERIOD_S = 1e-3


def parse_stalls(text, cpu=None):
    """wake_probe's stall lines as dicts {cpu, start, end, late_ms} (CLOCK_MONOTONIC seconds)."""
    stalls = []
    for line in text.splitlines():
        m = PROBE_LINE.search(line)
        if not m:
            continue
        end, late = float(m.group(2)), int(m.group(3)) * 1e-6
        stalls.append({"cpu": int(m.group(1)) if cpu is None else cpu, "start": end - late, "end": end,
                       "late_ms": late * 1e3})
    return stalls


def cycle_clock_start(log_text):
    """The bridge's cycle clock start on CLOCK_MONOTONIC [s], None when its log does not say."""
    m = CLOCK_LINE.search(log_text)
    return float(m.group(1)) if m else None


def within(t, stalls, before=0.0, after=0.0, min_ms=0.0):
    """The longest stall with t in [start - before, end + after] and at least min_ms long, else None."""
    best = None
    for s in stalls:
        if s["late_ms"] >= min_ms and s["start"] - before <= t <= s["end"] + after:
            if best is None or s["late_ms"] > best["late_ms"]:
                best = s
    return best


SAFE_COMMAND_TIMEOUT, SAFE_DEADLINE_MISSED = 1, 2  # msg::SAFE_* (idl/Health.idl)
# The 10 ms DDS deadline on the bridge's JointCommand reader fires after 10 ms without a command its
# receive thread processed: a stall of the chain's CPU plus the ~1.8 ms the chain needs after it, or a
# stall of the bridge's own CPU (its receive thread waits too), and Fast DDS 2.9.1 rounds its deadline
# timer to whole milliseconds.
DEADLINE_STALL_MS = 7.0


def attribute(timing_rows, safe_ticks, stalls, clock_start, trip_stall_ms=1.5, first_safe_reason=None,
              chain_cpus=None):
    """The criteria and whose each failure is.

    timing_rows: bridge_timing.csv rows as dicts (tick, wall_s, fresh_command, arrival_us); safe_ticks: the
    ticks with a safe_reason in bridge.csv, in order; stalls: parse_stalls(); clock_start: the bridge's cycle
    clock start (CLOCK_MONOTONIC s); first_safe_reason: the safe_reason bits of the first safe tick (None:
    the command watchdog's); chain_cpus: the CPUs of the four controllers (None: every CPU). A trip is the
    machine's only when it is the command watchdog's (a stall of the chain's CPUs of at least
    trip_stall_ms) or the DDS deadline's (one of at least DEADLINE_STALL_MS); a malformed command, an
    operator request or a start-up timeout is never the machine's. A stall of the bridge's own CPU cannot
    starve the watchdog (the bridge skips the cycles it missed), so only the chain's count for its trip;
    for a deadline trip and for a tick without a fresh command every CPU's do. Returns the verdict dict
    written to acceptance.json."""
    wall = {int(float(r["tick"])): float(r["wall_s"]) for r in timing_rows}
    first_cmd = next((i for i, r in enumerate(timing_rows) if float(r["fresh_command"]) != 0), None)
    counted = timing_rows[first_cmd:] if first_cmd is not None else []
    # Ticks and latency are judged up to the first safe-mode tick: after it the robot is on joint damping
    # (it falls), and what the controllers do then says nothing about the supervised run.
    if safe_ticks:
        counted = [r for r in counted if int(float(r["tick"])) < safe_ticks[0]]
    missed = [r for r in counted if float(r["fresh_command"]) == 0]
    missed_platform = [r for r in missed
                       if within(clock_start + float(r["wall_s"]), stalls, PERIOD_S, PERIOD_S) is not None]
    # State -> torque: the state's publication to the command's delivery by the transport (arrival_us; the
    # bridge applies it at the next cycle's start, which latency_us includes: at least a period).
    latencies = sorted(float(r["arrival_us"]) for r in counted
                       if float(r["fresh_command"]) != 0 and float(r["arrival_us"]) >= 0)
    p99 = latencies[min(len(latencies) - 1, int(0.99 * len(latencies)))] if latencies else float("nan")
    ticks = len(counted)
    out = {
        "ticks_recorded": len(timing_rows),
        "ticks": ticks,
        "safe_mode_ticks": len(safe_ticks),
        "missed_ticks": len(missed),
        "missed_fraction": len(missed) / ticks if ticks else float("nan"),
        "missed_ticks_in_stalls": len(missed_platform),
        "missed_fraction_outside_stalls": (len(missed) - len(missed_platform)) / ticks if ticks else float("nan"),
        "arrival_us_p99": p99,
        "stalls": len(stalls),
        "stalls_over_3ms": sum(s["late_ms"] > 3 for s in stalls),
        "stall_max_ms": max((s["late_ms"] for s in stalls), default=0.0),
        "first_safe_tick": safe_ticks[0] if safe_ticks else None,
        "first_safe_stall": None,
    }
    met = {"safe_mode": not safe_ticks, "missed": out["missed_fraction"] <= 1e-3, "latency": p99 <= 1000.0}
    explained = {"safe_mode": True, "missed": out["missed_fraction_outside_stalls"] <= 1e-3,
                 "latency": False}
    if safe_ticks:
        reason = SAFE_COMMAND_TIMEOUT if first_safe_reason is None else int(first_safe_reason)
        out["first_safe_reason"] = reason
        t = wall.get(safe_ticks[0])
        if reason == SAFE_COMMAND_TIMEOUT:
            need, which = trip_stall_ms, [x for x in stalls if chain_cpus is None or x["cpu"] in chain_cpus]
        elif reason == SAFE_DEADLINE_MISSED:
            need, which = DEADLINE_STALL_MS, stalls
        else:
            need, which = None, []
        s = (within(clock_start + t, which, 0.0, 3 * PERIOD_S, need)
             if t is not None and need is not None else None)
        out["first_safe_stall"] = s
        explained["safe_mode"] = s is not None
    out["met"] = met
    if all(met.values()):
        out["verdict"] = "met"
    elif all(met[k] or explained[k] for k in met):
        out["verdict"] = "not met: the machine's stalls"
    else:
        out["verdict"] = "not met: not explained by the machine's stalls"
    return out


def chain_cpus(run_dir):
    """The CPUs the four controllers ran on (launch.json's scheduling_obtained), None when unknown."""
    try:
        launch = json.loads((Path(run_dir) / "launch.json").read_text())
    except (OSError, ValueError):
        return None
    cpus = set()
    for p in launch.get("processes", []):
        if p.get("name") in ("state_estimator", "dcm_planner", "cam_optimizer", "wbc") and p.get("runs"):
            cpus.update((p["runs"][-1].get("scheduling_obtained") or {}).get("cpus") or [])
    return cpus or None


def machine_facts():
    """What of the machine bears on its stalls: the kernel, its preemption model when readable, and the
    kernel's DAMON monitors (kdamond samples the whole physical memory every sample interval in
    non-preemptible chunks of 0.3-0.9 ms: on this PREEMPT_NONE VM a periodic delay of the chain, every
    500 ms; test/bench/PROFILE.md)."""
    facts = {"kernel": os.uname().release + " " + os.uname().version}
    try:
        facts["preempt"] = Path("/sys/kernel/debug/sched/preempt").read_text().strip()
    except OSError:
        facts["preempt"] = None
    damon = []
    for k in sorted(Path("/sys/kernel/mm/damon/admin/kdamonds").glob("[0-9]*")):
        entry = {"kdamond": k.name}
        try:
            entry["state"] = (k / "state").read_text().strip()
            for c in sorted((k / "contexts").glob("[0-9]*")):
                entry["sample_us"] = int((c / "monitoring_attrs" / "intervals" / "sample_us").read_text())
                entry["operations"] = (c / "operations").read_text().strip()
        except (OSError, ValueError):
            pass
        damon.append(entry)
    facts["damon"] = damon
    return facts


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--bin-dir", default=str(REPO / "build" / "release" / "bin"))
    ap.add_argument("--seconds", type=int, default=60)
    ap.add_argument("--scenario", default="stand")
    ap.add_argument("--run-dir", default=None)
    ap.add_argument("--domain", type=int, default=61)
    ap.add_argument("--probe-priority", type=int, default=95)
    ap.add_argument("--probe-threshold-us", type=int, default=300)
    ap.add_argument("--trip-stall-ms", type=float, default=1.5)
    ap.add_argument("--analyze", action="store_true",
                    help="run nothing: attribute the run already in --run-dir (its probe/ and recordings) again")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--damon-off", action="store_true",
                    help="stop the kernel's DAMON monitors that are on for the run, and start them again after")
    a = ap.parse_args(argv)
    for kv in a.set:
        key = kv.split("=", 1)[0]
        if "=" not in kv:
            print("realtime_acceptance.py: --set %r: expected KEY=VALUE" % kv, file=sys.stderr)
            return 2
        if key in RELAXING_KEYS:
            print("realtime_acceptance.py: --set %s relaxes the production supervision; this check runs it as "
                  "shipped" % key, file=sys.stderr)
            return 2
    if not 1 <= a.seconds <= 3600:
        print("realtime_acceptance.py: --seconds %d: expected 1..3600" % a.seconds, file=sys.stderr)
        return 2
    bin_dir = Path(a.bin_dir)
    for exe in () if a.analyze else ("toro_launch", "toro_report", "wake_probe"):
        if not (bin_dir / exe).is_file():
            print("realtime_acceptance.py: %s not in %s (build with -DTORO_BUILD_BENCHMARKS=ON)" % (exe, bin_dir),
                  file=sys.stderr)
            return 2
    run_dir = Path(a.run_dir or time.strftime("runs/realtime_acceptance_%Y%m%dT%H%M%SZ", time.gmtime()))
    if not a.analyze and run_dir.exists() and any(run_dir.iterdir()):
        print("realtime_acceptance.py: %s is not empty: a run folder of its own (or --analyze it)" % run_dir,
              file=sys.stderr)
        return 2
    run_dir.mkdir(parents=True, exist_ok=True)
    probe_dir = run_dir / "probe"
    probe_dir.mkdir(exist_ok=True)

    stopped_damon = []
    if a.damon_off and not a.analyze:
        for d in machine_facts()["damon"]:
            if d.get("state") != "on":
                continue
            state = Path("/sys/kernel/mm/damon/admin/kdamonds") / d["kdamond"] / "state"
            try:
                state.write_text("off\n")
            except OSError as e:
                print("realtime_acceptance.py: --damon-off: cannot stop kdamond.%s: %s" % (d["kdamond"], e),
                      file=sys.stderr)
                return 2
            stopped_damon.append(state)
    try:
        return run(a, bin_dir, run_dir, probe_dir, stopped_damon)
    finally:
        for state in stopped_damon:
            try:
                state.write_text("on\n")
            except OSError as e:
                print("realtime_acceptance.py: could not start %s again: %s" % (state, e), file=sys.stderr)


def run(a, bin_dir, run_dir, probe_dir, stopped_damon):
    if a.analyze:
        cpus = sorted(int(f.stem[3:]) for f in probe_dir.glob("cpu*.txt"))
        return analyze(a, run_dir, probe_dir, cpus, None, None, stopped_damon)
    cpus = sorted(os.sched_getaffinity(0))
    probes = []
    for c in cpus:  # longer than the run: start-up and stop included
        f = open(probe_dir / ("cpu%d.txt" % c), "w")
        probes.append((c, f, subprocess.Popen(
            [str(bin_dir / "wake_probe"), "--cpu", str(c), "--seconds", str(a.seconds + 60),
             "--priority", str(a.probe_priority), "--threshold-us", str(a.probe_threshold_us)],
            stdout=f, stderr=subprocess.STDOUT)))
    launch = [str(bin_dir / "toro_launch"), "--profile", str(REPO / "deploy" / "profiles" / "toro.yaml"),
              "--bin-dir", str(bin_dir), "--mode", "realtime", "--ticks", str(a.seconds * 1000),
              "--scenario", a.scenario, "--set", "realtime_scheduling=on", "--run-dir", str(run_dir),
              "--domain", str(a.domain)]
    for kv in a.set:
        launch += ["--set", kv]
    print("realtime_acceptance.py: probes on CPUs %s, then %s" % (cpus, " ".join(launch)), flush=True)
    try:
        launched = subprocess.run(launch, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL).returncode
    finally:
        for _, f, p in probes:
            p.send_signal(signal.SIGTERM)
            p.wait()
            f.close()
    refused = [c for c, _, p in probes if p.returncode not in (0, -signal.SIGTERM)]
    if refused:
        print("realtime_acceptance.py: wake_probe failed on CPU %s (%s)" % (refused, probe_dir), file=sys.stderr)
        return 2
    subprocess.run([str(bin_dir / "toro_report"), str(run_dir)], stdout=subprocess.DEVNULL,
                   stderr=subprocess.DEVNULL)
    return analyze(a, run_dir, probe_dir, cpus, launched, launch, stopped_damon)


def analyze(a, run_dir, probe_dir, cpus, launched, launch, stopped_damon):
    try:
        timing = read_csv(run_dir / "recording" / "bridge_timing.csv")
        bridge = read_csv(run_dir / "recording" / "bridge.csv")
        clock = cycle_clock_start((run_dir / "logs" / "sim_bridge.log").read_text())
    except OSError as e:
        print("realtime_acceptance.py: the run left no recordings (launcher exit %s): %s" % (launched, e),
              file=sys.stderr)
        return 2
    if clock is None:
        print("realtime_acceptance.py: logs/sim_bridge.log does not say where its cycle clock starts",
              file=sys.stderr)
        return 2
    stalls = []
    for c in cpus:
        stalls += parse_stalls((probe_dir / ("cpu%d.txt" % c)).read_text(), c)
    safe_rows = [r for r in bridge if float(r["safe_reason"]) != 0]
    safe = [int(float(r["tick"])) for r in safe_rows]
    out = attribute(timing, safe, stalls, clock, a.trip_stall_ms,
                    int(float(safe_rows[0]["safe_reason"])) if safe_rows else None, chain_cpus(run_dir))
    if a.analyze:  # the run's own record of the machine and the command, not today's
        try:
            before = json.loads((run_dir / "acceptance.json").read_text())
            launched, launch = before.get("launcher_exit"), before.get("command")
            facts, stopped = before.get("machine"), before.get("damon_stopped_for_the_run", [])
            threshold = before.get("probe_threshold_us", a.probe_threshold_us)
        except (OSError, ValueError):
            facts, stopped, threshold = None, [], None
    else:
        facts, stopped = machine_facts(), [str(p.parent.name) for p in stopped_damon]
        threshold = a.probe_threshold_us
    out["launcher_exit"] = launched
    out["machine"] = facts
    out["damon_stopped_for_the_run"] = stopped
    out["probe_threshold_us"] = threshold
    out["cpus"] = cpus
    out["command"] = launch
    # The ticks the run was asked for (its own command when re-analysed): a run that ended early, or whose
    # launcher failed, gets no verdict, whatever its recordings say until then.
    expected = int(launch[launch.index("--ticks") + 1]) if launch and "--ticks" in launch else None
    short = expected is not None and out["ticks_recorded"] < 0.95 * expected
    if (launched not in (0, None)) or short:
        out["verdict"] = "no verdict: the run failed (launcher exit %s, %d ticks recorded of %s)" % (
            launched, out["ticks_recorded"], expected)
    (run_dir / "acceptance.json").write_text(json.dumps(out, indent=1) + "\n")
    print("realtime_acceptance.py: %s (%s)" % (out["verdict"], run_dir / "acceptance.json"))
    if out["verdict"].startswith("no verdict"):
        return 2
    print("  safe-mode ticks %d (first at tick %s%s)" % (
        out["safe_mode_ticks"], out["first_safe_tick"],
        ", inside a %.1f ms stall of CPU %d" % (out["first_safe_stall"]["late_ms"], out["first_safe_stall"]["cpu"])
        if out["first_safe_stall"] else ""))
    print("  ticks without a fresh command %d of %d before safe mode (%.3f %%; %.3f %% outside the machine's stalls)" % (
        out["missed_ticks"], out["ticks"], 100 * out["missed_fraction"],
        100 * out["missed_fraction_outside_stalls"]))
    print("  state -> command arrival p99 %.0f us; the machine: %d stalls over %s us, %d over 3 ms, max %.1f ms" % (
        out["arrival_us_p99"], out["stalls"], threshold, out["stalls_over_3ms"], out["stall_max_ms"]))
    for d in (out["machine"] or {}).get("damon", []):
        if d.get("state") == "on":
            print("  note: the kernel's DAMON monitor kdamond.%s is on (%s, sampling every %s us): its "
                  "non-preemptible sampling delays the chain periodically on a PREEMPT_NONE kernel" % (
                      d["kdamond"], d.get("operations"), d.get("sample_us")))
    return {"met": 0, "not met: the machine's stalls": 3}.get(out["verdict"], 1)


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
