#!/usr/bin/python3
"""Stand-up report of a run folder: the `standup` block of summary.json and the paper's figures.

    deploy/report/standup_report.py RUN_DIR [--verdict]

Reads recording/planner.csv (phases, references, switch diagnostics), recording/bridge.csv (the
simulator's ground truth; CAN runs: recording/ground_truth.csv joined by tick), recording/wbc.csv
(commanded and achieved CoM wrench, hand forces) and recording/cam.csv (CAM reference and the optimizer's
CAM), writes the `standup` block into RUN_DIR/summary.json (created if missing, other keys kept) and one
PNG per figure into RUN_DIR/plots/ (laid out like Figs. 6-9, 11 of Zambella et al., RA-L 2023).

Verdicts come from the ground truth, not from the controller: "upright and still" = pelvis tilt < 5 deg,
CoM height >= 95 % of z_f, CoM within 2 cm of (0, 0) in x/y, |CoM velocity| < 2 cm/s; success = upright
and still within 2.5 s of the command and for the next 3 s (or to the end of the run, if at least 3 s).
With --verdict the last line printed is a one-line verdict and the exit code is 0 on success, 1 otherwise.
Uses Debian's python3-numpy and python3-matplotlib (deploy/install_deps.sh installs them).
"""
import json
import math
import os
import sys

import numpy as np

MASS = 79.2
G = 9.81
TILT_MAX = math.radians(5.0)
HOLD_S = 3.0
WITHIN_S = 2.5
PHASES = {0: "idle", 1: "hold", 2: "push", 3: "rise", 4: "standing", 5: "abort"}
SWITCH_CAUSES = {0: "not_reached", 1: "dcm_condition", 2: "fixed_time", 3: "push_timeout"}
DETACH_CAUSES = {0: "not_yet", 1: "singularity", 2: "switch"}


def read(path):
    if not os.path.exists(path):
        return None
    data = np.genfromtxt(path, delimiter=",", names=True, dtype=float)
    if data.size == 0:
        return None
    return np.atleast_1d(data)


def by_tick(table, ticks, name):
    """Column `name` of `table` at the given ticks (NaN where the table has no row)."""
    out = np.full(len(ticks), np.nan)
    if table is None or name not in table.dtype.names:
        return out
    index = {int(t): i for i, t in enumerate(table["tick"])}
    for k, t in enumerate(ticks):
        i = index.get(int(t))
        if i is not None:
            out[k] = table[name][i]
    return out


def first_true_run(mask, times, hold):
    """First time from which `mask` stays true for `hold` seconds (or to the end if that is >= hold)."""
    n = len(mask)
    i = 0
    while i < n:
        if not mask[i]:
            i += 1
            continue
        j = i
        while j < n and mask[j]:
            j += 1
        if times[j - 1] - times[i] >= hold - 1.5e-3:
            return times[i], times[j - 1] - times[i]
        i = j
    return None, 0.0


def analyse(run):
    rec = os.path.join(run, "recording")
    planner = read(os.path.join(rec, "planner.csv"))
    bridge = read(os.path.join(rec, "bridge.csv"))
    truth = read(os.path.join(rec, "ground_truth.csv"))
    wbc = read(os.path.join(rec, "wbc.csv"))
    cam = read(os.path.join(rec, "cam.csv"))
    if planner is None or bridge is None:
        return None, "no planner.csv or bridge.csv"
    gt = truth if truth is not None else bridge
    ticks = planner["tick"]
    t = planner["time"]
    last = planner[-1]
    command = float(last["command_time"])
    switch = float(last["switch_time"])
    detach = float(last["detach_time"])
    zf = float(last["z_f"])
    g = {n: by_tick(gt, ticks, "gt_" + n) for n in
         ("com_x", "com_y", "com_z", "com_vx", "com_vy", "com_vz", "base_qx", "base_qy", "base_qz", "base_qw",
          "r_hand_fx", "r_hand_fy", "r_hand_fz", "l_hand_fx", "l_hand_fy", "l_hand_fz")}
    contact_fx = sum(by_tick(gt, ticks, "gt_%s_fx" % c) for c in ("r_sole", "l_sole", "r_hand", "l_hand"))
    tilt = np.arccos(np.clip(1.0 - 2.0 * (g["base_qx"] ** 2 + g["base_qy"] ** 2), -1.0, 1.0))
    speed = np.sqrt(g["com_vx"] ** 2 + g["com_vy"] ** 2 + g["com_vz"] ** 2)
    block = {
        "command_time_s": command if command >= 0 else None,
        "switch_time_s": switch if switch >= 0 else None,
        "switch_cause": SWITCH_CAUSES.get(int(last["switch_cause"]), "?"),
        "detach_time_s": detach if detach >= 0 else None,
        "detach_cause": DETACH_CAUSES.get(int(last["detach_cause"]), "?"),
        "planner_standing_time_s": float(last["standing_time"]) if last["standing_time"] >= 0 else None,
        "rise_height_m": zf if zf > 0 else None,
        "final_phase": PHASES.get(int(last["phase"]), "?"),
    }
    push = (t >= command) & ((t < switch) if switch >= 0 else np.ones_like(t, bool)) if command >= 0 else \
        np.zeros_like(t, bool)
    wc_x = by_tick(wbc, ticks, "com_wrench_ach_fx")
    wcmd_x = by_tick(wbc, ticks, "com_wrench_des_fx")
    if push.any():
        block["max_abs_wc_x_push_N"] = float(np.nanmax(np.abs(wc_x[push])))
        block["max_abs_wc_cmd_x_push_N"] = float(np.nanmax(np.abs(wcmd_x[push])))
        block["max_abs_com_acc_x_push_m_s2"] = float(np.nanmax(np.abs(contact_fx[push])) / MASS)
        block["max_abs_com_vel_x_push_m_s"] = float(np.nanmax(np.abs(g["com_vx"][push])))
    if command >= 0:
        after = t >= command
        block["max_abs_com_vel_x_m_s"] = float(np.nanmax(np.abs(g["com_vx"][after])))
    success = False
    if zf > 0 and command >= 0:
        ok = (tilt < TILT_MAX) & (g["com_z"] >= 0.95 * zf) & (np.hypot(g["com_x"], g["com_y"]) < 0.02) & \
             (speed < 0.02)
        ok &= t >= command
        start, held = first_true_run(ok, t, HOLD_S)
        block["upright_and_still_time_s"] = start
        block["time_to_upright_s"] = (start - command) if start is not None else None
        block["upright_held_s"] = held
        success = start is not None and start - command <= WITHIN_S
        block["final_com_error_m"] = float(math.sqrt(g["com_x"][-1] ** 2 + g["com_y"][-1] ** 2 +
                                                     (g["com_z"][-1] - zf) ** 2))
    fell = bool(np.nanmin(g["com_z"]) < 0.5)
    block["fell"] = fell
    block["success"] = bool(success and not fell)
    if cam is not None:
        fb = cam["status"] == 2 if "status" in cam.dtype.names else np.zeros(len(cam), bool)
        block["cam_fallback_ticks"] = int(fb.sum())
    series = dict(t=t, planner=planner, g=g, tilt=tilt, wc_x=wc_x, wcmd_x=wcmd_x, zf=zf, command=command,
                  switch=switch, detach=detach, cam=cam, ticks=ticks, wbc=wbc)
    return block, series


def marks(ax, s):
    for when, label, style in ((s["command"], "command", "k:"), (s["switch"], "switch", "r--"),
                               (s["detach"], "detach", "m-.")):
        if when is not None and when >= 0:
            ax.axvline(when, color=style[0], linestyle=style[1:], linewidth=0.8, label=label)
    standing = s["planner"]["standing_time"][-1]
    if standing >= 0:
        ax.axvline(standing, color="g", linestyle=":", linewidth=0.8, label="standing")


def pitch_deg(qx, qy, qz, qw):
    """Pitch [deg] of unit quaternions (x, y, z, w) (arrays): the y rotation of the z-y-x Euler angles."""
    return np.degrees(np.arcsin(np.clip(2 * (qw * qy - qz * qx), -1, 1)))


def finish(axes, s):
    """Phase marks, the time label and the legend on every axis."""
    for a in axes:
        marks(a, s)
        a.set_xlabel("time [s]")
        a.legend(loc="best", fontsize=8)


def plot(run, s):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    out = os.path.join(run, "plots")
    os.makedirs(out, exist_ok=True)
    t, p, g = s["t"], s["planner"].copy(), s["g"]
    invalid = p["valid"] == 0  # IDLE ticks before the first valid estimate: no references, no DCM
    for name in p.dtype.names:
        if name not in ("tick", "time", "valid", "phase"):
            p[name][invalid] = np.nan
    t_end = min(t[-1], (s["command"] if s["command"] >= 0 else 0.0) + 3.5)
    written = []

    def save(fig, name):
        for a in fig.axes:
            if a.get_xlim()[1] > t_end + 0.2:
                a.set_xlim(0.0, t_end)
        fig.tight_layout()
        path = os.path.join(out, name)
        fig.savefig(path, dpi=110)
        plt.close(fig)
        written.append(path)

    # Fig. 6: CoM wrench along x, commanded (w_c^cmd) and achieved by the QP (w_c).
    fig, ax = plt.subplots(2, 1, figsize=(8, 6))
    for a, lim in zip(ax, (None, (0, max(0.6, s["switch"] + 0.2 if s["switch"] > 0 else 0.6)))):
        a.plot(t, s["wcmd_x"], "b", label=r"$w_c^{cmd,x}$")
        a.plot(t, s["wc_x"], "r", label=r"$w_c^x$ (QP)")
        marks(a, s)
        a.set_xlabel("time [s]")
        a.set_ylabel("force [N]")
        if lim:
            a.set_xlim(*lim)
    ax[0].legend(loc="best", fontsize=8)
    ax[0].set_title("CoM wrench along x (cf. Fig. 6)")
    save(fig, "fig6_com_wrench_x.png")

    # Fig. 7: CoM, DCM, VRP along x and z with references and xi_cutoff.
    fig, ax = plt.subplots(2, 1, figsize=(8, 7))
    for a, axis in zip(ax, ("x", "z")):
        a.plot(t, g["com_" + axis], "k", label="CoM (ground truth)")
        a.plot(t, p["com_ref_" + axis], "k--", label="CoM reference")
        a.plot(t, p["dcm_" + axis], "b", label="DCM (estimate)")
        a.plot(t, p["vrp_" + axis], "g", alpha=0.6, label="VRP (estimate)")
        if axis == "x":
            a.plot(t, p["dcm_cutoff_x"], "r:", label=r"$\xi_{cutoff}$")
            a.axhspan(-0.095, 0.095, color="y", alpha=0.2, label="support (feet)")
            a.set_ylim(-0.4, 0.8)
        else:
            a.set_ylim(0.6, 1.2)
        marks(a, s)
        a.set_ylabel(axis + " [m]")
        a.set_xlabel("time [s]")
    ax[0].legend(loc="upper right", fontsize=7, ncol=2)
    ax[0].set_title("CoM, DCM and VRP (cf. Figs. 7, 11)")
    save(fig, "fig7_com_dcm_vrp.png")

    # Fig. 8: CAM reference and the optimizer's CAM; tau_y^ref.
    fig, ax = plt.subplots(2, 1, figsize=(8, 6))
    ax[0].plot(t, p["cam_ref_y"], "r", label=r"$l_{c,y}^{ref}$")
    cam = s["cam"]
    if cam is not None and "cam_achieved_y" in cam.dtype.names:
        ax[0].plot(t, by_tick(cam, s["ticks"], "cam_achieved_y"), "b", label="optimizer CAM (9)")
    est_cam = by_tick(read(os.path.join(run, "recording", "estimator.csv")), s["ticks"], "cam_y")
    if not np.all(np.isnan(est_cam)):
        ax[0].plot(t, est_cam, "g", alpha=0.6, label="estimated CAM")
    ax[0].set_ylabel(r"$l_{c,y}$ [kg m$^2$/s]")
    ax[1].plot(t, p["cam_rate_ref_y"], "r", label=r"$\tau_y^{ref}$")
    ax[1].set_ylabel(r"$\tau_y^{ref}$ [N m]")
    finish(ax, s)
    ax[0].set_title("Centroidal angular momentum (cf. Fig. 8)")
    save(fig, "fig8_cam.png")

    # Fig. 9: waist pitch and elbows: reference, command, measured.
    fig, ax = plt.subplots(2, 1, figsize=(8, 6))
    ax[0].plot(t, pitch_deg(*(p["waist_ref_q" + c] for c in "xyzw")), "y--", label="reference")
    if cam is not None and "waist_cmd_qw" in cam.dtype.names:
        ax[0].plot(t, pitch_deg(*(by_tick(cam, s["ticks"], "waist_cmd_q" + c) for c in "xyzw")), "r",
                   label="command (CAM QP)")
    ax[0].plot(t, pitch_deg(*(g["base_q" + c] for c in "xyzw")), "b", label="measured")
    ax[0].set_ylabel("waist pitch [deg]")
    ax[1].plot(t, np.degrees(p["elbow_min"]), "b", label="smaller elbow angle")
    ax[1].axhline(40.0, color="r", linestyle="--", label="singularity threshold")
    ax[1].set_ylabel("elbow [deg]")
    finish(ax, s)
    ax[0].set_title("Waist and arms (cf. Fig. 9)")
    save(fig, "fig9_waist_elbows.png")

    # Hand normal forces (ground truth, magnitude) and the QP's commanded hand forces.
    fig, ax = plt.subplots(1, 1, figsize=(8, 3.5))
    for hand, color in (("r_hand", "b"), ("l_hand", "g")):
        f = np.sqrt(g[hand + "_fx"] ** 2 + g[hand + "_fy"] ** 2 + g[hand + "_fz"] ** 2)
        ax.plot(t, f, color, label=hand + " |f| (ground truth)")
        wbc = s["wbc"]
        if wbc is not None:
            c = np.sqrt(sum(by_tick(wbc, s["ticks"], "cmd_%s_f%s" % (hand, a)) ** 2 for a in "xyz"))
            ax.plot(t, c, color + "--", label=hand + " commanded")
    marks(ax, s)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("force [N]")
    ax.legend(loc="best", fontsize=7)
    ax.set_title("Hand contact forces")
    save(fig, "hand_forces.png")
    return written


def main(argv):
    if len(argv) < 2 or argv[1] in ("-h", "--help"):
        print(__doc__)
        return 2
    run = argv[1]
    verdict = "--verdict" in argv
    block, series = analyse(run)
    summary_path = os.path.join(run, "summary.json")
    summary = {}
    if os.path.exists(summary_path):
        try:
            with open(summary_path) as f:
                summary = json.load(f)
        except ValueError:
            summary = {}
    if block is None:
        summary["standup"] = {"error": series}
        with open(summary_path, "w") as f:
            json.dump(summary, f, indent=2)
        print("standup_report: %s: %s" % (run, series), file=sys.stderr)
        return 1 if verdict else 0
    summary["standup"] = block
    with open(summary_path, "w") as f:
        json.dump(summary, f, indent=2)
    try:
        written = plot(run, series)
    except Exception as e:  # the numbers are written; a plotting failure must not hide them
        print("standup_report: plots failed: %s" % e, file=sys.stderr)
        written = []
    print("standup_report: wrote %s (standup block) and %d figures" % (summary_path, len(written)))
    if verdict:
        def f(v, fmt="%.3f"):
            return "-" if v is None else fmt % v
        print("VERDICT: %s — command %s s, switch %s s (%s), detach %s s (%s), upright and still %s s after "
              "the command, max |w_c^x| %s N, max |xdot_c^x| %s m/s" % (
                  "STOOD UP" if block["success"] else "FAILED", f(block["command_time_s"], "%.3f"),
                  f(block["switch_time_s"]), block["switch_cause"], f(block["detach_time_s"]),
                  block["detach_cause"], f(block.get("time_to_upright_s")),
                  f(block.get("max_abs_wc_x_push_N"), "%.1f"), f(block.get("max_abs_com_vel_x_push_m_s"))))
        return 0 if block["success"] else 1
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
