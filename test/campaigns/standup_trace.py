#!/usr/bin/python3
"""What the soles and the hips do in a stand-up run, tick by tick (to find why a sole slid).

  test/campaigns/standup_trace.py RUN_DIR [--every N] [--from S] [--to S]

Reads RUN_DIR/recording/{bridge,wbc,planner}.csv (a lockstep run of the launcher or an integration test's
run folder, e.g. /tmp/toro_standup_wall_<pid>) and prints, every N ticks (default 25) from S to S seconds
after the stand-up command (default 0 to 1.6):
  ground truth (bridge.csv): CoM height and x, pelvis pitch [deg], applied hip pitch / hip roll / right knee
    torques [N m], per sole the world contact force (fx, fy, fz) [N] and |f_t|/f_z;
  the wbc's view (wbc.csv): the desired minus achieved CoM wrench (fx, fz [N], ty [N m]) -- what the QP
    gave up -- and per sole the commanded CoP (x, y) [m] in world axes about the sole frame.
Reads the recordings with deploy/report/report.py (numpy). Exit 2 on a missing or empty recording (named).
"""
import argparse
import os
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "deploy", "report"))
import report  # noqa: E402  (after the path: the one reader of a run's recordings, deploy/report/report.py)


def fail(message):
    print(f"standup_trace: {message}", file=sys.stderr)
    sys.exit(2)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir")
    ap.add_argument("--every", type=int, default=25, help="print every N ticks (default 25)")
    ap.add_argument("--from", dest="t_from", type=float, default=0.0, help="[s] after the command")
    ap.add_argument("--to", dest="t_to", type=float, default=1.6, help="[s] after the command")
    a = ap.parse_args()
    if a.every < 1:
        ap.error("--every must be >= 1")
    try:
        np = report.import_numpy()
    except report.MissingModule as e:
        fail(str(e))
    run = report.Run(a.run_dir)
    for name, table in (("bridge.csv", run.bridge), ("wbc.csv", run.wbc), ("planner.csv", run.planner)):
        if table is None:
            fail(f"{a.run_dir}/recording/{name} is missing or empty")
    last = run.planner[-1]
    t_cmd = float(last["command_time"])
    print(f"command {t_cmd:.3f} s, switch {last['switch_time']:.3f} s, detach {last['detach_time']:.3f} s, "
          f"standing {last['standing_time']:.3f} s")
    if t_cmd < 0:
        fail("the stand-up was never commanded in this run")
    t = run.bridge["time"] - t_cmd
    keep = (np.arange(len(t)) % a.every == 0) & (t >= a.t_from) & (t <= a.t_to)
    ticks = run.bridge["tick"][keep]
    b = lambda name: report.by_tick(run.bridge, ticks, name)  # noqa: E731
    w = lambda name: report.by_tick(run.wbc, ticks, name)  # noqa: E731
    pitch = report.pitch_deg([b("gt_base_q" + c) for c in "xyzw"])
    cols = {k: b(k) for k in ("gt_com_z", "gt_com_x", "tau_applied_r_hip_pitch", "tau_applied_l_hip_pitch",
                              "tau_applied_r_hip_roll", "tau_applied_l_hip_roll", "tau_applied_r_knee")}
    soles = ("r_sole", "l_sole")
    force = {s: [b(f"gt_{s}_f{c}") for c in "xyz"] for s in soles}
    gave_up = {k: w("com_wrench_des_" + k) - w("com_wrench_ach_" + k) for k in ("fx", "fz", "ty")}
    cmd = {s: (w(f"cmd_{s}_fz"), w(f"cmd_{s}_tx"), w(f"cmd_{s}_ty")) for s in soles}
    for k, tk in enumerate(t[keep]):
        c = {n: v[k] for n, v in cols.items()}
        line = (f"t+{tk:5.3f} z {c['gt_com_z']:.3f} x {c['gt_com_x']:+.3f} pitch {pitch[k]:5.1f} "
                f"hip_pitch {c['tau_applied_r_hip_pitch']:+6.1f}/{c['tau_applied_l_hip_pitch']:+6.1f} "
                f"hip_roll {c['tau_applied_r_hip_roll']:+6.1f}/{c['tau_applied_l_hip_roll']:+6.1f} "
                f"r_knee {c['tau_applied_r_knee']:+6.1f}")
        for s in soles:
            fx, fy, fz = (f[k] for f in force[s])
            line += f" | {s} ({fx:+5.0f},{fy:+5.0f},{fz:5.0f}) {np.hypot(fx, fy) / max(fz, 1.0):.2f}"
        if not np.isnan(gave_up["fx"][k]):
            line += (f" || des-ach fx {gave_up['fx'][k]:+5.0f} fz {gave_up['fz'][k]:+5.0f} "
                     f"ty {gave_up['ty'][k]:+5.0f}")
            for s in soles:
                fz, tx, ty = (v[k] for v in cmd[s])
                if fz > 1.0:
                    line += f" cop_{s} ({-ty / fz:+.3f},{tx / fz:+.3f})"
        print(line)


if __name__ == "__main__":
    main()
