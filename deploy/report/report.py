#!/usr/bin/python3
"""The report of a run folder: the stand-up block of summary.json, every figure, report.html.

    deploy/report/report.py RUN_DIR [--wbc-limits JSON]

toro_report runs this after writing RUN_DIR/summary.json (with $TORO_PYTHON or the python3 found at
configure time); --wbc-limits carries the eq. (22) torque limits and the hands' contact normals of the run's
wbc configuration ({"source", "tau_max": {joint: N m}, "hands": {hand: {"normal", "max_normal_force"}}}).
It writes
  summary.json        the `standup` block (stand-up runs, i.e. with recording/planner.csv; other keys kept)
  plots/NAME.png/.svg every figure, matplotlib; stand-up runs laid out like Figs. 6-9 and 11 of Zambella
                      et al., RA-L 2023; the planner's phases (hold, push, rise after the switch,
                      standing) shaded and the switch and the hands' detach marked on every axis; the
                      external pushes (ground truth) shaded likewise
  plots/figures.json  the figures drawn, with their captions (report.html is made from it)
  report.html         summary.json as a table and every figure (relative links, no external resources)
Exit codes: 0 written; 2 bad arguments or no run folder; 3 numpy or matplotlib missing (report.html still
written, with the table and the error); 4 some figure failed (the others and report.html written).
Uses Debian's python3-numpy and python3-matplotlib (deploy/install_deps.sh installs them).

standup_report.py RUN_DIR [--verdict] (the verdict of the integration tests, run_demo.sh and the
campaigns) is standup_main() here.
"""
import html
import json
import math
import os
import sys

MASS = 79.2
G = 9.81
TILT_MAX = math.radians(5.0)
HOLD_S = 3.0
WITHIN_S = 2.5
ELBOW_SINGULARITY_DEG = 40.0  # the planner's arm-singularity threshold (paper §IV-B1)
PHASES = {0: "idle", 1: "hold", 2: "push", 3: "rise", 4: "standing", 5: "abort"}
SWITCH_CAUSES = {0: "not_reached", 1: "dcm_condition", 2: "fixed_time", 3: "push_timeout"}
DETACH_CAUSES = {0: "not_yet", 1: "singularity", 2: "switch"}
SIDES = ("r", "l")
LEG_JOINTS = ("hip_roll", "hip_pitch", "hip_yaw", "knee", "ankle_roll", "ankle_pitch")
ARM_JOINTS = ("shoulder_pitch", "shoulder_roll", "shoulder_yaw", "elbow", "wrist_yaw", "wrist_roll")
TRUNK_JOINTS = ("waist_yaw", "neck_yaw", "neck_pitch")
SUPPORT_X = 0.095  # half the sole length (0.19 m, wbc contacts.feet.sole_length): Figs. 7, 11 yellow area
PAPER_WINDOW_S = 3.5  # the stand-up figures show the command and this much after it

EXIT_BAD_ARGS, EXIT_MISSING_MODULE, EXIT_FIGURE_FAILED = 2, 3, 4


class MissingModule(Exception):
    pass


def import_numpy():
    global np
    try:
        import numpy
    except ImportError as e:
        raise MissingModule("numpy (Debian package python3-numpy): %s" % e)
    np = numpy
    return numpy


def import_pyplot():
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError as e:
        raise MissingModule("matplotlib (Debian package python3-matplotlib): %s" % e)
    matplotlib.rcParams.update({"svg.fonttype": "none", "font.size": 9, "legend.fontsize": 7,
                                "axes.titlesize": 9, "axes.grid": True, "grid.alpha": 0.3})
    return plt


# ---------------------------------------------------------------------------------------------------
# Recordings


def read(path):
    """A recording as a numpy structured array (one field per column), None when absent or empty."""
    if not os.path.exists(path):
        return None
    data = np.genfromtxt(path, delimiter=",", names=True, dtype=float)
    if data.size == 0:
        return None
    return np.atleast_1d(data)


def by_tick(table, ticks, name):
    """Column `name` of `table` at the given ticks (NaN where the table has no row; the last row of a
    tick recorded twice)."""
    out = np.full(len(ticks), np.nan)
    if table is None or name not in table.dtype.names:
        return out
    src = table["tick"].astype(np.int64)
    order = np.argsort(src, kind="stable")
    sorted_ticks = src[order]
    want = np.asarray(ticks).astype(np.int64)
    pos = np.searchsorted(sorted_ticks, want, side="right") - 1
    hit = pos >= 0
    hit[hit] = sorted_ticks[pos[hit]] == want[hit]
    out[hit] = table[name][order[pos[hit]]]
    return out


class Run:
    """The run folder's recordings, read once, each column joinable onto a tick axis."""

    def __init__(self, run):
        self.dir = run
        rec = os.path.join(run, "recording")
        self.bridge = read(os.path.join(rec, "bridge.csv"))
        self.truth = read(os.path.join(rec, "ground_truth.csv"))  # CAN runs: the drive emulator's
        self.planner = read(os.path.join(rec, "planner.csv"))
        self.wbc = read(os.path.join(rec, "wbc.csv"))
        self.cam = read(os.path.join(rec, "cam.csv"))
        self.estimator = read(os.path.join(rec, "estimator.csv"))

    def gt(self, ticks, name):
        """Ground truth column gt_<name> at the ticks: the sim bridge's, else the emulator's."""
        src = self.bridge if self.bridge is not None and "gt_" + name in self.bridge.dtype.names else self.truth
        return by_tick(src, ticks, "gt_" + name)


# ---------------------------------------------------------------------------------------------------
# The stand-up block of summary.json


def pitch_deg(q):
    """Pitch [deg] (rotation about y of the ZYX Euler angles) of quaternions q = (qx, qy, qz, qw), arrays."""
    qx, qy, qz, qw = q
    return np.degrees(np.arcsin(np.clip(2 * (qw * qy - qz * qx), -1, 1)))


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


def standup_block(r):
    """The `standup` block, or (None, reason) when the run is no stand-up run.

    Verdicts come from the ground truth, not from the controller: "upright and still" = pelvis tilt
    < 5 deg, CoM height >= 95 % of z_f, CoM within 2 cm of (0, 0) in x/y, |CoM velocity| < 2 cm/s;
    success = upright and still within 2.5 s of the command and for the next 3 s (or to the end of the
    run, if at least 3 s)."""
    planner = r.planner
    if planner is None or r.bridge is None:
        return None, "no planner.csv or bridge.csv"
    ticks = planner["tick"]
    t = planner["time"]
    last = planner[-1]
    command = float(last["command_time"])
    switch = float(last["switch_time"])
    detach = float(last["detach_time"])
    zf = float(last["z_f"])
    g = {n: r.gt(ticks, n) for n in ("com_x", "com_y", "com_z", "com_vx", "com_vy", "com_vz", "base_qx",
                                     "base_qy")}
    contact_fx = sum(r.gt(ticks, "%s_fx" % c) for c in ("r_sole", "l_sole", "r_hand", "l_hand"))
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
    wc_x = by_tick(r.wbc, ticks, "com_wrench_ach_fx")
    wcmd_x = by_tick(r.wbc, ticks, "com_wrench_des_fx")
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
    if r.cam is not None:
        fb = r.cam["status"] == 2 if "status" in r.cam.dtype.names else np.zeros(len(r.cam), bool)
        block["cam_fallback_ticks"] = int(fb.sum())
    return block, None


# ---------------------------------------------------------------------------------------------------
# Phases and events drawn on every axis

PHASE_STYLE = {1: ("hold", "#9e9e9e"), 2: ("push", "#ff9800"), 3: ("rise", "#2196f3"),
               4: ("standing", "#4caf50"), 5: ("abort", "#f44336")}


class Events:
    """Shaded spans (the planner's phases, the external pushes) and marked instants (switch, detach)."""

    def __init__(self, r):
        self.spans = []  # (t0, t1, label, color)
        self.lines = []  # (t, label, color, linestyle)
        p = r.planner
        if p is not None:
            t, phase = p["time"], p["phase"].astype(int)
            starts = np.flatnonzero(np.r_[True, phase[1:] != phase[:-1]])
            ends = np.r_[starts[1:], len(t)]
            for s, e in zip(starts, ends):
                if phase[s] in PHASE_STYLE:
                    label, color = PHASE_STYLE[phase[s]]
                    self.spans.append((t[s], t[min(e, len(t) - 1)], label, color))
            last = p[-1]
            if last["switch_time"] >= 0:
                self.lines.append((float(last["switch_time"]), "switch (%s)" % SWITCH_CAUSES.get(
                    int(last["switch_cause"]), "?"), "#d32f2f", "--"))
            if last["detach_time"] >= 0:
                self.lines.append((float(last["detach_time"]), "hands detach (%s)" % DETACH_CAUSES.get(
                    int(last["detach_cause"]), "?"), "#8e24aa", "-."))
        b = r.bridge
        if b is not None and "gt_ext_fx" in b.dtype.names:
            f = np.sqrt(b["gt_ext_fx"] ** 2 + b["gt_ext_fy"] ** 2 + b["gt_ext_fz"] ** 2)
            on = np.nan_to_num(f) > 0
            edges = np.flatnonzero(np.diff(np.r_[0, on.astype(int), 0]))
            for s, e in zip(edges[0::2], edges[1::2]):
                self.spans.append((b["time"][s], b["time"][e - 1], "external push", "#e91e63"))

    def draw(self, ax):
        for t0, t1, _, color in self.spans:
            ax.axvspan(t0, t1, color=color, alpha=0.10, linewidth=0)
            ax.axvline(t0, color=color, linewidth=0.6, alpha=0.8)
        for t, _, color, style in self.lines:
            ax.axvline(t, color=color, linestyle=style, linewidth=0.9)

    def handles(self):
        """Legend entries, one per kind (the phases in the order they came)."""
        from matplotlib.lines import Line2D
        from matplotlib.patches import Patch
        out, seen = [], set()
        for _, _, label, color in self.spans:
            if label not in seen:
                seen.add(label)
                out.append(Patch(facecolor=color, alpha=0.25, edgecolor=color, label=label))
        for t, label, color, style in self.lines:
            out.append(Line2D([], [], color=color, linestyle=style, label="%s %.3f s" % (label, t)))
        return out


# ---------------------------------------------------------------------------------------------------
# Figures


class Figures:
    """Draws the figures into RUN/plots/ and keeps the list (name, title, caption) for report.html."""

    def __init__(self, run, plt, limits):
        self.run, self.plt, self.limits = run, plt, limits or {}
        self.out = os.path.join(run.dir, "plots")
        os.makedirs(self.out, exist_ok=True)
        self.events = Events(run)
        self.drawn, self.failed = [], []
        b = run.bridge
        self.ticks, self.t = b["tick"], b["time"]
        p = run.planner
        self.standup = p is not None and float(p[-1]["command_time"]) >= 0
        if self.standup:
            command = float(p[-1]["command_time"])
            self.window = (0.0, min(self.t[-1], command + PAPER_WINDOW_S))
        else:
            self.window = (self.t[0], self.t[-1])

    def new(self, rows, cols=1, height=2.3, width=10.0, sharex=True):
        fig, ax = self.plt.subplots(rows, cols, figsize=(width, 0.6 + height * rows), sharex=sharex,
                                    squeeze=False, layout="constrained")
        return fig, list(ax.flat)

    def finish(self, fig, axes, name, title, caption, window=None, windows=None, legend_axes=None):
        """Phases and events on every axis, the time window (one for all, or `windows` one per axis),
        legends outside the plot area, the time label under the bottom row (every axis when the windows
        differ), then the PNG and the SVG."""
        windows = windows or [window or self.window] * len(axes)
        for a, w in zip(axes, windows):
            self.events.draw(a)
            a.set_xlim(*w)
        bottom = max(a.get_subplotspec().rowspan.stop for a in axes)
        for a in axes:
            if a.get_subplotspec().rowspan.stop == bottom or len(set(windows)) > 1:
                a.set_xlabel("time [s]")
        for i, a in enumerate(axes if legend_axes is None else legend_axes):
            handles, _ = a.get_legend_handles_labels()
            if i == 0:
                handles += self.events.handles()
            if handles:
                a.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
        fig.suptitle(title)
        for ext in ("png", "svg"):
            fig.savefig(os.path.join(self.out, "%s.%s" % (name, ext)), dpi=110)
        self.plt.close(fig)
        self.drawn.append({"name": name, "title": title, "caption": caption})

    def draw(self, name, fn):
        try:
            fn()
        except Exception as e:  # one figure failing must not cost the others (or the report)
            self.plt.close("all")
            self.failed.append({"name": name, "error": "%s: %s" % (type(e).__name__, e)})

    def all(self):
        if self.standup:
            self.draw("fig6_com_wrench_x", self.fig6)
            self.draw("fig7_com_dcm_vrp", self.fig7)
            self.draw("fig8_cam", self.fig8)
            self.draw("fig9_waist_arms", self.fig9)
            self.draw("fig11_control", self.fig11)
            self.draw("hand_forces", self.hand_forces)
        self.draw("com_dcm", self.com_dcm)
        self.draw("contact_forces", self.contact_forces)
        self.draw("torques_legs", lambda: self.torques("torques_legs", "Leg joint torques", [
            ["%s_%s" % (s, j) for s in SIDES] for j in LEG_JOINTS]))
        self.draw("torques_arms", lambda: self.torques("torques_arms", "Arm joint torques", [
            ["%s_%s" % (s, j) for s in SIDES] for j in ARM_JOINTS]))
        self.draw("torques_trunk", lambda: self.torques("torques_trunk", "Waist and neck torques", [
            [j] for j in TRUNK_JOINTS]))
        self.draw("joint_positions", self.joint_positions)
        self.draw("com_error", self.com_error)
        self.draw("safe_reason", self.safe_reason)

    # -- helpers
    def planner_col(self, name):
        """A planner column on the bridge's ticks, NaN where the planner had no valid estimate (IDLE)."""
        v = by_tick(self.run.planner, self.ticks, name)
        v[by_tick(self.run.planner, self.ticks, "valid") == 0] = np.nan
        return v

    def gt(self, name):
        return self.run.gt(self.ticks, name)

    def wbc(self, name):
        return by_tick(self.run.wbc, self.ticks, name)

    def hand_normal_force(self, hand, source):
        """Normal force of a hand [N]: the force along the wbc's contact normal when known, else |f|."""
        f = [source("%s_f%s" % (hand, a)) for a in "xyz"]
        n = self.limits.get("hands", {}).get(hand, {}).get("normal")
        if n is None:
            return np.sqrt(f[0] ** 2 + f[1] ** 2 + f[2] ** 2), "|f|"
        return f[0] * n[0] + f[1] * n[1] + f[2] * n[2], "f·n"

    def paper_zoom(self):
        p = self.run.planner[-1]
        end = float(p["switch_time"]) + 0.2 if p["switch_time"] > 0 else 0.5
        return (0.0, max(0.5, end))

    # -- the stand-up figures (paper layouts)
    def wrench_x(self, a):
        a.plot(self.t, self.wbc("com_wrench_des_fx"), "b", linewidth=1, label=r"$w_c^{cmd,x}$ (commanded)")
        a.plot(self.t, self.wbc("com_wrench_ach_fx"), "r", linewidth=1, label=r"$w_c^x$ (QP contact forces)")
        a.set_ylabel("CoM force x [N]")

    def fig6(self):
        fig, ax = self.new(2, sharex=False)
        for a in ax:
            self.wrench_x(a)
        ax[0].set_title("(a) the stand-up")
        ax[1].set_title("(b) focused on the push")
        self.finish(fig, ax, "fig6_com_wrench_x", "CoM wrench along x (cf. Fig. 6)",
                    "The CoM force along x commanded to the wrench distribution QP, w_c^cmd, and the one "
                    "its contact forces achieve, w_c; (b) the push in detail.",
                    windows=[self.window, self.paper_zoom()])

    def com_dcm_vrp(self, a, axis):
        a.plot(self.t, self.gt("com_" + axis), "k", linewidth=1.2, label="CoM (ground truth)")
        a.plot(self.t, self.planner_col("com_ref_" + axis), "k--", linewidth=1, label="CoM reference")
        a.plot(self.t, self.planner_col("dcm_" + axis), "b", linewidth=1, label="DCM (estimate)")
        a.plot(self.t, self.planner_col("vrp_" + axis), "g", linewidth=0.8, alpha=0.7, label="VRP (estimate)")
        if axis == "x":
            a.plot(self.t, self.planner_col("dcm_cutoff_x"), "r:", linewidth=1.2, label=r"$\xi_{cutoff}^x$")
            a.axhspan(-SUPPORT_X, SUPPORT_X, color="y", alpha=0.25, label="feet support (x)")
            a.set_ylim(-0.4, 0.8)
        else:
            a.set_ylim(0.6, 1.2)
        a.set_ylabel("%s [m]" % axis)

    def fig7(self):
        fig, ax = self.new(2, height=2.6)
        for a, axis in zip(ax, "xz"):
            self.com_dcm_vrp(a, axis)
            a.set_title("(%s) along %s" % ("a" if axis == "x" else "b", axis))
        self.finish(fig, ax, "fig7_com_dcm_vrp", "CoM, DCM and VRP (cf. Fig. 7)",
                    "Solid: the CoM (ground truth) and the planner's DCM and VRP; dashed: the CoM reference; "
                    "dotted: the switch condition's cutoff DCM xi_cutoff (17); yellow: the feet's extent "
                    "along x (the support when the hands have detached). VRP estimate, not reference: "
                    "the planner records no VRP reference.")

    def fig8(self):
        fig, ax = self.new(2)
        ax[0].plot(self.t, self.planner_col("cam_ref_y"), "r", label=r"$l_{c,y}^{ref}$ (planner)")
        cam = self.run.cam
        if cam is not None and "cam_achieved_y" in cam.dtype.names:
            ax[0].plot(self.t, by_tick(cam, self.ticks, "cam_achieved_y"), "b", label="optimizer CAM (9)")
        est = by_tick(self.run.estimator, self.ticks, "cam_y")
        if not np.all(np.isnan(est)):
            ax[0].plot(self.t, est, "g", alpha=0.6, label="estimated CAM")
        ax[0].set_ylabel(r"$l_{c,y}$ [kg m$^2$/s]")
        ax[0].set_title("(a) CAM reference and the optimizer's CAM")
        ax[1].plot(self.t, self.planner_col("cam_rate_ref_y"), "r", label=r"$\tau_y^{ref}$")
        ax[1].set_ylabel(r"$\tau_y^{ref}$ [N m]")
        ax[1].set_title(r"(b) its rate $\tau_y^{ref}$, (20)-(21)")
        self.finish(fig, ax, "fig8_cam", "Centroidal angular momentum about y (cf. Fig. 8)",
                    "The planner's CAM reference l_c,y^ref and the CAM the whole-body motion optimizer "
                    "produces; below, tau_y^ref = d l_c,y^ref / dt.")

    def fig9(self):
        fig, ax = self.new(4, height=2.0)
        cam = self.run.cam
        ax[0].plot(self.t, pitch_deg([self.planner_col("waist_ref_q" + c) for c in "xyzw"]), "y--",
                   linewidth=1.5, label="reference")
        if cam is not None and "waist_cmd_qw" in cam.dtype.names:
            ax[0].plot(self.t, pitch_deg([by_tick(cam, self.ticks, "waist_cmd_q" + c) for c in "xyzw"]), "r",
                       label="command (CAM optimizer)")
        ax[0].plot(self.t, pitch_deg([self.gt("base_q" + c) for c in "xyzw"]), "b", label="measured (truth)")
        ax[0].set_ylabel("pitch [deg]")
        ax[0].set_title("(a) waist (pelvis) pitch")
        for a, joint, letter in ((ax[1], "r_shoulder_pitch", "b"), (ax[2], "r_elbow", "c")):
            if cam is not None and joint + "_cmd" in cam.dtype.names:
                a.plot(self.t, np.degrees(by_tick(cam, self.ticks, joint + "_cmd")), "r",
                       label="command (CAM optimizer)")
            a.plot(self.t, np.degrees(by_tick(self.run.bridge, self.ticks, "q_" + joint)), "b", label="measured")
            a.set_ylabel("q [deg]")
            a.set_title("(%s) %s" % (letter, joint))
        ax[3].plot(self.t, np.degrees(self.planner_col("elbow_min")), "b", label="smaller elbow angle")
        ax[3].axhline(ELBOW_SINGULARITY_DEG, color="r", linestyle="--", label="singularity threshold")
        ax[3].set_ylabel("elbow [deg]")
        ax[3].set_title("(d) arm singularity monitor (hands detach below the threshold)")
        self.finish(fig, ax, "fig9_waist_arms", "Waist and right arm (cf. Fig. 9)",
                    "Dashed yellow: the planner's waist reference; red: the commands the CAM optimizer "
                    "gives; blue: measured. The left arm mirrors the right (omitted, as in the paper). The "
                    "planner records no arm joint reference.")

    def fig11(self):
        fig, ax = self.new(3, height=2.3)
        self.wrench_x(ax[0])
        ax[0].set_title("(a) CoM wrench along x")
        self.com_dcm_vrp(ax[1], "x")
        ax[1].set_title("(b) CoM, DCM and VRP along x")
        self.com_dcm_vrp(ax[2], "z")
        ax[2].set_title("(c) CoM, DCM and VRP along z")
        self.finish(fig, ax, "fig11_control", "Control results (cf. Fig. 11)",
                    "Dashed: commanded, solid: measured (CoM: ground truth; DCM, VRP: the planner's "
                    "estimates). Yellow: the feet's extent along x.")

    def hand_forces(self):
        fig, ax = self.new(2)
        for a, hand in zip(ax, ("r_hand", "l_hand")):
            f, how = self.hand_normal_force(hand, self.gt)
            a.plot(self.t, f, "b", label="%s (ground truth)" % how)
            c, _ = self.hand_normal_force(hand, lambda n: self.wbc("cmd_" + n))
            a.plot(self.t, c, "r--", label="%s commanded (QP)" % how)
            fmax = self.limits.get("hands", {}).get(hand, {}).get("max_normal_force")
            if fmax is not None and fmax <= 2.0 * max(1.0, np.nanmax(np.abs(np.r_[f, c, 0.0]))):
                a.axhline(fmax, color="k", linestyle=":", label=r"$f_\perp$ max")
            a.set_ylabel("normal force [N]")
            a.set_title(hand)
        hands = self.limits.get("hands", {})
        self.finish(fig, ax, "hand_forces", "Hand contact normal forces",
                    "The hands' contact forces along the contact normal n of the wbc configuration (%s), "
                    "from the simulator (ground truth) and commanded by the QP; f_perp max drawn when "
                    "within twice the plot's range." % (
                        "; ".join("%s: n = %s, f_perp max = %g N" % (h, v.get("normal"), v.get("max_normal_force"))
                                  for h, v in hands.items()) if hands else "unknown: |f| drawn"))

    # -- every run
    def com_dcm(self):
        fig, ax = self.new(3, height=2.0)
        cmd = {a: self.wbc("com_cmd_" + a) for a in "xyz"}
        for a, axis in zip(ax, "xyz"):
            a.plot(self.t, self.gt("com_" + axis), "k", linewidth=1.2, label="CoM (ground truth)")
            a.plot(self.t, cmd[axis], "k--", linewidth=1, label="CoM command (wbc)")
            dcm = by_tick(self.run.estimator, self.ticks, "dcm_" + axis)
            if self.run.estimator is not None:
                dcm[by_tick(self.run.estimator, self.ticks, "valid") == 0] = np.nan
            a.plot(self.t, dcm, "b", linewidth=0.9, label="DCM (estimate)")
            a.set_ylabel("%s [m]" % axis)
        self.finish(fig, ax, "com_dcm", "CoM and DCM, the whole run",
                    "The CoM (ground truth), the CoM the wbc was commanded and the estimator's DCM.",
                    window=(self.t[0], self.t[-1]))

    def contact_forces(self):
        fig, ax = self.new(2)
        for foot, color in (("r_sole", "b"), ("l_sole", "g")):
            ax[0].plot(self.t, self.gt(foot + "_fz"), color, linewidth=1, label=foot + " (ground truth)")
            ax[0].plot(self.t, self.wbc("cmd_%s_fz" % foot), color + "--", linewidth=0.9, label=foot + " commanded")
        ax[0].set_ylabel("normal force z [N]")
        ax[0].set_title("(a) feet")
        for hand, color in (("r_hand", "b"), ("l_hand", "g")):
            f, how = self.hand_normal_force(hand, self.gt)
            ax[1].plot(self.t, f, color, linewidth=1, label="%s %s (ground truth)" % (hand, how))
        ext = np.sqrt(sum(self.gt("ext_f" + a) ** 2 for a in "xyz"))
        if np.nanmax(np.r_[ext, 0.0]) > 0:
            ax[1].plot(self.t, ext, "m", linewidth=1, label="external push |f|")
        ax[1].set_ylabel("force [N]")
        ax[1].set_title("(b) hands and external pushes")
        self.finish(fig, ax, "contact_forces", "Contact forces, the whole run",
                    "Normal forces of the soles and hands (ground truth; commanded by the wbc's QP, dashed) "
                    "and the external pushes on the pelvis.", window=(self.t[0], self.t[-1]))

    def torques(self, name, title, grid):
        tau_max = self.limits.get("tau_max", {})
        rows, cols = len(grid), len(grid[0])
        fig, ax = self.new(rows, cols, height=1.45, width=11.0)
        for i, row in enumerate(grid):
            for j, joint in enumerate(row):
                a = ax[i * cols + j]
                col = "tau_applied_" + joint
                a.plot(self.t, by_tick(self.run.bridge, self.ticks, col), "b", linewidth=0.9, label="applied")
                if joint in tau_max:
                    for sign in (1, -1):
                        a.axhline(sign * tau_max[joint], color="r", linestyle="--", linewidth=0.9,
                                  label=r"$\pm\bar\tau$ (22)" if sign > 0 else None)
                a.set_title(joint, pad=2)
                a.set_ylabel("τ [N m]")
        source = ("tau_bar = %s x the URDF effort (%s, %s)" % (
            self.limits.get("torque_limit_fraction"), self.limits.get("source"), self.limits.get("urdf"))
            if tau_max else "the (22) limits are unknown (no wbc configuration in the run), not drawn")
        self.finish(fig, ax, name, title, "Torques the bridge applied, with the limits of the QP's torque "
                    "constraint (22), -tau_bar <= tau <= tau_bar: %s." % source,
                    window=(self.t[0], self.t[-1]), legend_axes=[ax[cols - 1]])

    def joint_positions(self):
        fig, ax = self.new(3, height=2.2)
        groups = (("legs", ["%s_%s" % (s, j) for s in SIDES for j in ("hip_pitch", "knee", "ankle_pitch")]),
                  ("arms", ["%s_%s" % (s, j) for s in SIDES for j in ("shoulder_pitch", "elbow")]),
                  ("waist and neck", list(TRUNK_JOINTS)))
        for a, (label, joints) in zip(ax, groups):
            for j in joints:
                a.plot(self.t, np.degrees(by_tick(self.run.bridge, self.ticks, "q_" + j)), linewidth=0.9, label=j)
            a.set_ylabel("q [deg]")
            a.set_title(label)
        self.finish(fig, ax, "joint_positions", "Joint positions (measured)",
                    "The bridge's measured joint positions.", window=(self.t[0], self.t[-1]))

    def com_error(self):
        w = self.run.wbc
        st = self.wbc("step_status")
        err = np.sqrt(sum((self.gt("com_" + a) - self.wbc("com_cmd_" + a)) ** 2 for a in "xyz"))
        err[~np.isin(st, (0, 1))] = np.nan  # only ticks where the wbc computed torques (as summary.json)
        if w is None or np.all(np.isnan(err)):
            return
        fig, ax = self.new(1, height=2.5)
        ax[0].plot(self.t, err * 100.0, "b", linewidth=1, label=r"$|x_c - x_c^{cmd}|$")
        ax[0].set_ylabel("CoM error [cm]")
        self.finish(fig, ax, "com_error", "CoM error against the command (ground truth)",
                    "Distance of the CoM (ground truth) from the CoM the wbc was commanded, on the ticks the "
                    "wbc computed torques (summary.json com_error_*).", window=(self.t[0], self.t[-1]))

    def safe_reason(self):
        b = self.run.bridge
        if "safe_reason" not in b.dtype.names:
            return
        fig, ax = self.new(1, height=1.8)
        ax[0].step(self.t, b["safe_reason"], "r", where="post", linewidth=1, label="safe_reason")
        ax[0].set_ylabel("reason bits [-]")
        self.finish(fig, ax, "safe_reason", "Bridge safe-mode reason bits",
                    "The bridge's safe-mode reason bit field (0: not in safe mode).",
                    window=(self.t[0], self.t[-1]))


# ---------------------------------------------------------------------------------------------------
# report.html

CSS = """body{font-family:sans-serif;margin:1.5em;max-width:1200px;color:#222}
table{border-collapse:collapse;font-size:13px;margin-bottom:1.5em}
td,th{border:1px solid #ccc;padding:2px 8px;text-align:left;vertical-align:top}
th{background:#f0f0f0}td.v{font-family:monospace}
figure{margin:0 0 2em 0}figure img{max-width:100%;border:1px solid #ddd}
figcaption{font-size:13px;color:#444;max-width:1000px}.err{color:#b00020;font-weight:bold}
nav a{margin-right:1em}"""


def flatten(value, prefix=""):
    """(dotted key, value) rows of a JSON value; lists of numbers stay one row."""
    if isinstance(value, dict):
        rows = []
        for k, v in value.items():
            rows += flatten(v, "%s.%s" % (prefix, k) if prefix else k)
        return rows or [(prefix, "{}")]
    return [(prefix, value)]


def show(v):
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return "%.6g" % v
    if isinstance(v, list):
        return "[" + ", ".join(show(x) for x in v) + "]"
    return str(v)


def write_html(run_dir, errors=(), with_figures=True):
    """report.html from summary.json and plots/figures.json (both optional; the figures left out when
    not `with_figures`: none were drawn this time), with `errors` on top."""
    summary, figures = {}, {"figures": [], "failed": []}
    try:
        with open(os.path.join(run_dir, "summary.json")) as f:
            summary = json.load(f)
    except (OSError, ValueError) as e:
        errors = list(errors) + ["summary.json not readable: %s" % e]
    try:
        if with_figures:
            with open(os.path.join(run_dir, "plots", "figures.json")) as f:
                figures = json.load(f)
    except (OSError, ValueError):
        pass
    name = os.path.basename(os.path.abspath(run_dir))
    e = html.escape
    out = ["<!DOCTYPE html>", '<html lang="en"><head><meta charset="utf-8">',
           "<title>toro run report: %s</title><style>%s</style></head><body>" % (e(name), CSS),
           "<h1>Run %s</h1>" % e(name)]
    for msg in errors:
        out.append('<p class="err">%s</p>' % e(msg))
    for fail in figures.get("failed", []):
        out.append('<p class="err">figure %s not drawn: %s</p>' % (e(fail["name"]), e(fail["error"])))
    out.append('<nav><a href="#summary">summary.json</a>' + "".join(
        '<a href="#%s">%s</a>' % (e(f["name"]), e(f["name"])) for f in figures.get("figures", [])) + "</nav>")
    out.append('<h2 id="summary">summary.json</h2><table><tr><th>key</th><th>value</th></tr>')
    for k, v in flatten(summary):
        out.append('<tr><td>%s</td><td class="v">%s</td></tr>' % (e(k), e(show(v))))
    out.append("</table><h2>Figures</h2>")
    for f in figures.get("figures", []):
        n = e(f["name"])
        out.append('<figure id="%s"><h3>%s</h3><a href="plots/%s.svg"><img src="plots/%s.png" alt="%s"></a>'
                   '<figcaption>%s (<a href="plots/%s.svg">SVG</a>, <a href="plots/%s.png">PNG</a>)'
                   "</figcaption></figure>" % (n, e(f["title"]), n, n, n, e(f["caption"]), n, n))
    out.append("</body></html>\n")
    with open(os.path.join(run_dir, "report.html"), "w") as f:
        f.write("\n".join(out))


# ---------------------------------------------------------------------------------------------------
# Entry points


STANDUP_KEY = ',\n  "standup": '


def update_summary(run_dir, block_or_error):
    """Puts the `standup` block into summary.json (created if missing), as its last key: toro_report's
    text stays as it wrote it, byte for byte, and a block from an earlier call is replaced."""
    path = os.path.join(run_dir, "summary.json")
    block = json.dumps(block_or_error, indent=2).replace("\n", "\n  ")
    text = ""
    if os.path.exists(path):
        with open(path) as f:
            text = f.read()
    cut = text.find(STANDUP_KEY)
    base = (text[:cut] + "\n}\n") if cut >= 0 else text
    try:
        json.loads(base)
        head = base.rstrip()
        if not head.endswith("}"):
            raise ValueError("not an object")
        head = head[:-1].rstrip()
        new = head + (STANDUP_KEY if not head.endswith("{") else '\n  "standup": ') + block + "\n}\n"
        json.loads(new)
    except ValueError:  # no summary.json, or not toro_report's layout: a fresh file with the block
        summary = {}
        try:
            summary = json.loads(text)
        except ValueError:
            pass
        summary["standup"] = block_or_error
        new = json.dumps(summary, indent=2) + "\n"
    with open(path, "w") as f:
        f.write(new)


def draw_figures(run, limits):
    """Every figure and plots/figures.json; returns the Figures (drawn, failed)."""
    plt = import_pyplot()
    figs = Figures(run, plt, limits)
    figs.all()
    with open(os.path.join(figs.out, "figures.json"), "w") as f:
        json.dump({"figures": figs.drawn, "failed": figs.failed}, f, indent=2)
    return figs


def main(argv):
    args = argv[1:]
    if not args or args[0] in ("-h", "--help"):
        print(__doc__)
        return 0 if args else EXIT_BAD_ARGS
    run_dir, limits = args[0], None
    rest = args[1:]
    while rest:
        if rest[0] == "--wbc-limits" and len(rest) > 1:
            try:
                limits = json.loads(rest[1])
            except ValueError as e:
                print("report.py: --wbc-limits is not JSON: %s" % e, file=sys.stderr)
                return EXIT_BAD_ARGS
            rest = rest[2:]
        else:
            print("report.py: unknown argument '%s' (usage: report.py RUN_DIR [--wbc-limits JSON])" % rest[0],
                  file=sys.stderr)
            return EXIT_BAD_ARGS
    if not os.path.isdir(run_dir):
        print("report.py: '%s' is not a run folder" % run_dir, file=sys.stderr)
        return EXIT_BAD_ARGS
    try:
        import_numpy()
        run = Run(run_dir)
        if run.bridge is None:
            write_html(run_dir, ["no recording/bridge.csv: no figures"], with_figures=False)
            print("report.py: %s has no recording/bridge.csv: no figures" % run_dir, file=sys.stderr)
            return EXIT_BAD_ARGS
        if run.planner is not None and float(run.planner[-1]["command_time"]) >= 0:  # a stand-up run
            block, why = standup_block(run)
            update_summary(run_dir, block if block is not None else {"error": why})
        figs = draw_figures(run, limits)
    except MissingModule as e:
        msg = "figures not drawn: %s has no %s" % (sys.executable, e)
        print("report.py: %s; install it (deploy/install_deps.sh) or set TORO_PYTHON to a python3 that "
              "has it" % msg, file=sys.stderr)
        write_html(run_dir, [msg], with_figures=False)
        return EXIT_MISSING_MODULE
    write_html(run_dir)
    for fail in figs.failed:
        print("report.py: figure %s failed: %s" % (fail["name"], fail["error"]), file=sys.stderr)
    print("report.py: wrote %d figures (PNG, SVG) to %s and %s" % (
        len(figs.drawn), figs.out, os.path.join(run_dir, "report.html")))
    return EXIT_FIGURE_FAILED if figs.failed else 0


def standup_main(argv):
    """standup_report.py RUN_DIR [--verdict]: the `standup` block of summary.json (and report.html's
    table); the figures too when the run has none yet (toro_report draws them). With --verdict the last
    line printed is a one-line verdict and the exit code is 0 on success, 1 otherwise."""
    if len(argv) < 2 or argv[1] in ("-h", "--help"):
        print(standup_main.__doc__)
        return 2
    run_dir = argv[1]
    verdict = "--verdict" in argv
    try:
        import_numpy()
    except MissingModule as e:
        print("standup_report: %s has no %s" % (sys.executable, e), file=sys.stderr)
        return 1 if verdict else EXIT_MISSING_MODULE
    run = Run(run_dir)
    block, why = standup_block(run)
    summary_path = os.path.join(run_dir, "summary.json")
    if block is None:
        update_summary(run_dir, {"error": why})
        print("standup_report: %s: %s" % (run_dir, why), file=sys.stderr)
        return 1 if verdict else 0
    update_summary(run_dir, block)
    drawn = "report.html updated"
    if not os.path.exists(os.path.join(run_dir, "plots", "figures.json")):
        try:
            figs = draw_figures(run, None)
            drawn = "%d figures drawn (without the wbc limits: toro_report passes them)" % len(figs.drawn)
        except MissingModule as e:  # the numbers are written; a plotting failure must not hide them
            drawn = "no figures: %s has no %s" % (sys.executable, e)
            print("standup_report: %s" % drawn, file=sys.stderr)
    write_html(run_dir)
    print("standup_report: wrote %s (standup block), %s" % (summary_path, drawn))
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
