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
Exit 2 on a missing or unreadable recording (named).
"""
import argparse
import csv
import math
import sys


def fail(message):
    print(f"standup_trace: {message}", file=sys.stderr)
    sys.exit(2)


def load(run_dir, name):
    path = f"{run_dir}/recording/{name}"
    try:
        with open(path, newline="") as f:
            rows = list(csv.DictReader(f))
    except OSError as e:
        fail(f"cannot read {path}: {e.strerror}")
    if not rows:
        fail(f"{path} has no rows")
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir")
    ap.add_argument("--every", type=int, default=25, help="print every N ticks (default 25)")
    ap.add_argument("--from", dest="t_from", type=float, default=0.0, help="[s] after the command")
    ap.add_argument("--to", dest="t_to", type=float, default=1.6, help="[s] after the command")
    a = ap.parse_args()
    if a.every < 1:
        ap.error("--every must be >= 1")
    bridge, wbc, planner = (load(a.run_dir, n) for n in ("bridge.csv", "wbc.csv", "planner.csv"))
    try:
        t_cmd = float(planner[-1]["command_time"])
        print(f"command {t_cmd:.3f} s, switch {float(planner[-1]['switch_time']):.3f} s, "
              f"detach {float(planner[-1]['detach_time']):.3f} s, standing {planner[-1]['standing_time']} s")
    except KeyError as e:
        fail(f"planner.csv has no column {e}")
    if t_cmd < 0:
        fail("the stand-up was never commanded in this run")
    wbc_at = {int(float(r["tick"])): r for r in wbc}
    for i, r in enumerate(bridge):
        t = float(r["time"]) - t_cmd
        if i % a.every or not a.t_from <= t <= a.t_to:
            continue
        g = lambda k: float(r[k])  # noqa: E731
        qx, qy, qz, qw = (g(f"gt_base_q{c}") for c in "xyzw")
        pitch = math.degrees(math.asin(max(-1.0, min(1.0, 2 * (qw * qy - qz * qx)))))
        line = (f"t+{t:5.3f} z {g('gt_com_z'):.3f} x {g('gt_com_x'):+.3f} pitch {pitch:5.1f} "
                f"hip_pitch {g('tau_applied_r_hip_pitch'):+6.1f}/{g('tau_applied_l_hip_pitch'):+6.1f} "
                f"hip_roll {g('tau_applied_r_hip_roll'):+6.1f}/{g('tau_applied_l_hip_roll'):+6.1f} "
                f"r_knee {g('tau_applied_r_knee'):+6.1f}")
        for s in ("r_sole", "l_sole"):
            fx, fy, fz = (g(f"gt_{s}_f{c}") for c in "xyz")
            line += f" | {s} ({fx:+5.0f},{fy:+5.0f},{fz:5.0f}) {math.hypot(fx, fy) / max(fz, 1.0):.2f}"
        w = wbc_at.get(int(float(r["tick"])))
        if w is not None:
            d = lambda k: float(w[f"com_wrench_des_{k}"]) - float(w[f"com_wrench_ach_{k}"])  # noqa: E731
            line += f" || des-ach fx {d('fx'):+5.0f} fz {d('fz'):+5.0f} ty {d('ty'):+5.0f}"
            for s in ("r_sole", "l_sole"):
                fz = float(w[f"cmd_{s}_fz"])
                if fz > 1.0:
                    line += (f" cop_{s} ({-float(w[f'cmd_{s}_ty']) / fz:+.3f},"
                             f"{float(w[f'cmd_{s}_tx']) / fz:+.3f})")
        print(line)


if __name__ == "__main__":
    main()
