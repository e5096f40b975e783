#!/usr/bin/python3
"""The cost of one tick of the real chain: a lockstep run through toro_launch, then ticks/s, state -> torque
latency, CPU per tick of every process and where its threads spend it.

  tick_cost.py [--bin-dir DIR] [--ticks N] [--scenario stand] [--domain D] [--run-dir DIR] [--repeat R]
               [--json FILE] [--qos-file XML] [--cpus LIST] [--set KEY=VALUE ...]

Figures (each run; with --repeat the median of the runs is printed last):
  ticks/s, latency p50/p99   recording/bridge_timing.csv (ticks >= 200: the first ones include discovery)
  cpu_us/tick                health/<process>.json cpu_us_per_tick: getrusage(RUSAGE_SELF) of the whole
                             process (every thread) between the first and the last 10 Hz health sample
                             of the run, divided by the ticks in between (start-up and idle end left out)
  step_us p50                health/<process>.json step_time_us_p50 (the timed compute + publish)
  step cpu                   health/<process>.json step_cpu_us_per_tick: the CPU time of the steps' thread in
                             them (CLOCK_THREAD_CPUTIME_ID around compute + publish on one step in 7, less
                             the clock reads' own part measured at start-up; their mean times the steps),
                             per tick, over the same window as cpu_us/tick (a step's wall time also counts
                             the time it was preempted, and steps are skewed: their p50 is not what adds up)
  over step                  cpu_us/tick - step cpu: what a tick costs the process around its step (taking
                             samples, wake-ups, recording, health); "over p50" is cpu_us/tick - step p50
  switches/tick              health/<process>.json voluntary_switches_per_tick (getrusage ru_nvcsw over the
                             same window): how often the process's threads block and are woken again
                             (a thread that finds work already queued does not block, so this count
                             also moves with timing and load, +-15% between runs on a loaded machine)
  threads                    /proc/<pid>/task/*/stat utime+stime and status voluntary_ctxt_switches (per
                             tick) sampled every 100 ms over the whole run (start-up included): the main
                             thread, then the others (Fast DDS's receive, event and discovery threads,
                             unnamed), busiest first

CPU times are less sensitive to other load on the machine than wall-clock figures (ticks/s, latency),
but on a shared machine they still move by +-10% between runs: compare variants interleaved
(A B A B A B) and look at the medians. --cpus runs the whole chain (every process and thread inherits
the affinity) on the given CPUs, e.g. --cpus 1 to see what the chain costs on one core.
"""
import argparse
import csv
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[2]
PROCESSES = ["sim_bridge", "state_estimator", "dcm_planner", "cam_optimizer", "wbc"]
CLK_TCK = os.sysconf("SC_CLK_TCK")


def read_task(task_dir):
    """(utime + stime in s, voluntary context switches) of a /proc task, or None when it is gone."""
    try:
        text = Path(task_dir, "stat").read_text()
        status = Path(task_dir, "status").read_text()
    except OSError:
        return None
    fields = text[text.rindex(")") + 2 :].split()
    switches = next(int(l.split()[1]) for l in status.splitlines() if l.startswith("voluntary_ctxt_switches"))
    return (int(fields[11]) + int(fields[12])) / CLK_TCK, switches


def sample_threads(run_dir, seen):
    """Records the newest CPU time of every thread of every process of the run (seen[(name, tid)])."""
    for pid_file in (run_dir / "pids").glob("*.pid"):
        name = pid_file.stem
        try:
            pid = int(pid_file.read_text())
        except (OSError, ValueError):
            continue
        try:
            tids = os.listdir(f"/proc/{pid}/task")
        except OSError:
            continue
        for tid in tids:
            st = read_task(f"/proc/{pid}/task/{tid}")
            if st is not None:
                seen[(name, pid, int(tid))] = st


def percentile(sorted_values, q):
    if not sorted_values:
        return float("nan")
    return sorted_values[min(len(sorted_values) - 1, int(q * (len(sorted_values) - 1) + 0.5))]


def one_run(args, run_dir):
    cmd = (["taskset", "-c", args.cpus] if args.cpus else []) + [
        str(Path(args.bin_dir) / "toro_launch"), "--profile", str(REPO / "deploy/profiles/toro.yaml"),
        "--bin-dir", args.bin_dir, "--run-dir", str(run_dir), "--mode", "lockstep",
        "--scenario", args.scenario, "--ticks", str(args.ticks), "--domain", str(args.domain),
    ]
    if args.qos_file:
        cmd += ["--set", f"qos_file={Path(args.qos_file).resolve()}"]
    for kv in args.set:
        cmd += ["--set", kv]
    log = open(run_dir.parent / (run_dir.name + ".log"), "w")
    proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, cwd=REPO)
    seen = {}
    while proc.poll() is None:
        sample_threads(run_dir, seen)
        time.sleep(0.1)
    log.close()
    if proc.returncode != 0:
        sys.exit(f"tick_cost: toro_launch exited {proc.returncode}; see {log.name}")

    with open(run_dir / "recording" / "bridge_timing.csv") as f:
        rows = [r for r in csv.DictReader(f)]
    steady = [r for r in rows if int(float(r["tick"])) >= 200]
    lat = sorted(float(r["latency_us"]) for r in steady if float(r["fresh_command"]) > 0)
    t0, t1 = float(steady[0]["wall_s"]), float(steady[-1]["wall_s"])
    ticks_per_s = (len(steady) - 1) / (t1 - t0)

    res = {"ticks_per_s": ticks_per_s, "latency_p50_us": percentile(lat, 0.5),
           "latency_p99_us": percentile(lat, 0.99), "processes": {}}
    for name in PROCESSES:
        h = json.loads((run_dir / "health" / f"{name}.json").read_text())
        # Fast DDS 2.9 does not name its threads: tell the process's main thread from the others by tid.
        # Per thread: [cpu s, voluntary switches per tick of the run].
        ticks = args.ticks
        threads = {}
        others = sorted(((cpu, sw) for (pname, pid, tid), (cpu, sw) in seen.items() if pname == name and tid != pid),
                        reverse=True)
        for (pname, pid, tid), (cpu, sw) in seen.items():
            if pname == name and tid == pid:
                threads["main"] = [cpu, sw / ticks]
        for i, (cpu, sw) in enumerate(others):
            threads[f"t{i}"] = [cpu, sw / ticks]
        res["processes"][name] = {
            "cpu_us_per_tick": h.get("cpu_us_per_tick", float("nan")),
            "step_us_p50": h["step_time_us_p50"],
            "step_cpu_us": h.get("step_cpu_us_per_tick") if h.get("step_cpu_us_per_tick") is not None
            else float("nan"),
            "switches_per_tick": h.get("voluntary_switches_per_tick", float("nan")),
            "cpu_s_total": h.get("cpu_s_total", float("nan")),
            "threads_cpu_s": dict(sorted(threads.items(), key=lambda kv: -kv[1][0])),
        }
    return res


def print_run(title, r):
    print(f"== {title}: {r['ticks_per_s']:.0f} ticks/s, state->torque latency p50 {r['latency_p50_us']:.0f} us"
          f" p99 {r['latency_p99_us']:.0f} us (wall-clock: load-sensitive)")
    print(f"   {'process':16} {'cpu_us/tick':>11} {'step_us p50':>11} {'step cpu':>9} {'over step':>9}"
          f" {'over p50':>8} {'switches/tick':>13}   threads [cpu s / switches per tick, whole run]")
    total = switches = 0.0
    for name, p in r["processes"].items():
        total += p["cpu_us_per_tick"]
        switches += p["switches_per_tick"]
        th = ", ".join(f"{k} {v[0]:.2f}/{v[1]:.1f}" for k, v in list(p["threads_cpu_s"].items())[:4])
        print(f"   {name:16} {p['cpu_us_per_tick']:11.1f} {p['step_us_p50']:11.1f} {p['step_cpu_us']:9.1f} "
              f"{p['cpu_us_per_tick'] - p['step_cpu_us']:9.1f} {p['cpu_us_per_tick'] - p['step_us_p50']:8.1f} "
              f"{p['switches_per_tick']:13.1f}   {th}")
    print(f"   {'all':16} {total:11.1f} {'':11} {'':9} {'':9} {'':8} {switches:13.1f}")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--bin-dir", default=str(REPO / "build/bin"))
    ap.add_argument("--ticks", type=int, default=5000)
    ap.add_argument("--scenario", default="stand")
    ap.add_argument("--domain", type=int, default=100)
    ap.add_argument("--run-dir", default="/tmp/tick_cost")
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--json", default="")
    ap.add_argument("--qos-file", default="", help="Fast DDS XML profiles instead of deploy/qos/toro_qos.xml")
    ap.add_argument("--cpus", default="", help="CPU list for taskset (the chain inherits it), e.g. 1 or 0,1")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="a launcher setting (repeatable), e.g. realtime_scheduling=on")
    args = ap.parse_args()
    if args.ticks < 1000:
        sys.exit("tick_cost: --ticks must be >= 1000 (the first 200 are left out)")
    base = Path(args.run_dir)
    base.mkdir(parents=True, exist_ok=True)
    runs = []
    for i in range(args.repeat):
        run_dir = base / f"run{i}"
        subprocess.run(["rm", "-rf", str(run_dir)], check=True)
        runs.append(one_run(args, run_dir))
        print_run(f"run {i} ({args.scenario}, {args.ticks} ticks, {run_dir})", runs[-1])
    med = runs[0]
    if len(runs) > 1:
        med = {k: statistics.median(r[k] for r in runs) for k in ("ticks_per_s", "latency_p50_us", "latency_p99_us")}
        med["processes"] = {}
        for name in PROCESSES:
            ps = [r["processes"][name] for r in runs]
            med["processes"][name] = {k: statistics.median(p[k] for p in ps)
                                      for k in ("cpu_us_per_tick", "step_us_p50", "step_cpu_us",
                                                "switches_per_tick", "cpu_s_total")}
            med["processes"][name]["threads_cpu_s"] = ps[0]["threads_cpu_s"]
        print_run(f"median of {len(runs)} runs (threads: run 0)", med)
    if args.json:
        Path(args.json).write_text(json.dumps({"runs": runs, "median": med}, indent=1))


if __name__ == "__main__":
    main()
