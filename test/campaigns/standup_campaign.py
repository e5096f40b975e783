#!/usr/bin/python3
"""Helper of test/campaigns/standup_campaign.sh (grid, planner configs, CSV, success map).

    standup_campaign.py plan GRID_FILE PLAN_TSV      expand the grid into one line per run
    standup_campaign.py planner-config SRC MODE DST  a dcm_planner config: SRC with standup.switch.mode = MODE
    standup_campaign.py collect OUT_DIR              OUT_DIR/campaign.csv and OUT_DIR/success_map.png

The grid format is documented in test/campaigns/README.md. Uses only the standard library for `plan` and
`planner-config`, and Debian's python3-numpy / python3-matplotlib for `collect` (run with /usr/bin/python3).
"""
import csv
import json
import math
import os
import re
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "deploy", "report"))
import report  # noqa: E402  (after the path: the one way values are shown, deploy/report/report.py)

# Grid axes in CSV order, with their defaults (= the deploy profile's defaults: change nothing).
AXES = [
    ("scenario", "wall"),
    ("start_com_dx", "0"),
    ("mass_scale", "1"),
    ("com_offset", "0,0,0"),
    ("friction", "scenario"),
    ("sensor_noise", "config"),
    ("switch_mode", "config"),
]
AXIS_NAMES = [a for a, _ in AXES]
SWITCH_MODES = ("dcm", "fixed_time", "config")
TOP_KEYS = ("ticks", "axes", "rows")
DEFAULT_TICKS = 6000
# The standup block's fields (deploy/report/standup_report.py), in CSV order; others found are appended.
STANDUP_FIELDS = [
    "success", "fell", "switch_time_s", "switch_cause", "detach_time_s", "detach_cause", "time_to_upright_s",
    "max_abs_wc_x_push_N", "max_abs_com_vel_x_push_m_s", "final_com_error_m", "command_time_s",
    "planner_standing_time_s", "rise_height_m", "final_phase", "max_abs_wc_cmd_x_push_N",
    "max_abs_com_acc_x_push_m_s2", "max_abs_com_vel_x_m_s", "upright_and_still_time_s", "upright_held_s",
    "cam_fallback_ticks",
]
PLAN_COLUMNS = ["index", "name"] + AXIS_NAMES + ["ticks"]


class GridError(Exception):
    pass


# ---------------------------------------------------------------------------------------------- grid

def strip_comment(line):
    """The line without a # comment (a # inside quotes is kept)."""
    quote = None
    for i, ch in enumerate(line):
        if quote:
            if ch == quote:
                quote = None
        elif ch in "\"'":
            quote = ch
        elif ch == "#":
            return line[:i]
    return line


def split_flow(text, where):
    """Items of a flow sequence/mapping body split on top-level commas (quotes respected)."""
    items, cur, quote = [], "", None
    for ch in text:
        if quote:
            cur += ch
            if ch == quote:
                quote = None
        elif ch in "\"'":
            quote = ch
            cur += ch
        elif ch == ",":
            items.append(cur.strip())
            cur = ""
        else:
            cur += ch
    if quote:
        raise GridError("%s: unterminated quote" % where)
    if cur.strip() or items:
        items.append(cur.strip())
    return items


def scalar(text, where):
    text = text.strip()
    if len(text) >= 2 and text[0] == text[-1] and text[0] in "\"'":
        return text[1:-1]
    if not text:
        raise GridError("%s: empty value" % where)
    if any(c in text for c in "[]{}\"'"):
        raise GridError("%s: unexpected characters in '%s' (quote values that contain commas)" % (where, text))
    return text


def flow_list(text, where):
    text = text.strip()
    if not (text.startswith("[") and text.endswith("]")):
        return [scalar(text, where)]  # a single value
    values = [scalar(v, where) for v in split_flow(text[1:-1], where)]
    if not values:
        raise GridError("%s: empty list" % where)
    return values


def flow_map(text, where):
    text = text.strip()
    if not (text.startswith("{") and text.endswith("}")):
        raise GridError("%s: expected a {key: value, ...} mapping" % where)
    out = {}
    for item in split_flow(text[1:-1], where):
        if ":" not in item:
            raise GridError("%s: expected key: value, got '%s'" % (where, item))
        k, v = item.split(":", 1)
        k = k.strip()
        if k in out:
            raise GridError("%s: key '%s' given twice" % (where, k))
        out[k] = scalar(v, "%s: %s" % (where, k))
    return out


def check_value(axis, value, where):
    if axis == "switch_mode" and value not in SWITCH_MODES:
        raise GridError("%s: switch_mode '%s' is not one of %s" % (where, value, ", ".join(SWITCH_MODES)))
    if axis == "scenario" and not re.match(r"^[A-Za-z0-9_]+$", value):
        raise GridError("%s: scenario '%s' must be a shipped scenario name" % (where, value))
    if axis == "com_offset" and value.count(",") != 2:
        raise GridError("%s: com_offset '%s' is not DX,DY,DZ (quote it in a list: [\"0,0,0\", ...])" % (where, value))
    # The numbers are checked by sim_bridge itself at start-up (exit code 2 naming the --set key).


def check_known(what, name, known, where):
    if name not in known:
        raise GridError("%s: unknown %s '%s' (known: %s)" % (where, what, name, ", ".join(known)))


def named_entry(body, where, what, shape, known, seen):
    """(name, value) of a 'name: value' line whose name is one of `known` and not yet in `seen`."""
    if ":" not in body:
        raise GridError("%s: expected '%s'" % (where, shape))
    name, value = [s.strip() for s in body.split(":", 1)]
    check_known(what, name, known, where)
    if name in seen:
        raise GridError("%s: %s '%s' given twice" % (where, what, name))
    return name, value


def parse_grid(path):
    """Returns (ticks, list of run dicts)."""
    with open(path) as f:
        lines = f.readlines()
    top, axes, rows, section = {}, {}, [], None
    for n, raw in enumerate(lines, 1):
        line = strip_comment(raw).rstrip()
        if not line.strip():
            continue
        where = "%s:%d" % (path, n)
        indent = len(line) - len(line.lstrip())
        body = line.strip()
        if indent == 0:
            key, value = named_entry(body, where, "key", "key: value", TOP_KEYS, top)
            top[key] = value
            section = key if key in ("axes", "rows") else None
            if section and value:
                raise GridError("%s: '%s:' takes its entries on the following indented lines" % (where, key))
            continue
        if section == "axes":
            axis, value = named_entry(body, where, "axis", "axis: [values]", AXIS_NAMES, axes)
            axes[axis] = flow_list(value, "%s: %s" % (where, axis))
            for v in axes[axis]:
                check_value(axis, v, "%s: %s" % (where, axis))
        elif section == "rows":
            if not body.startswith("-"):
                raise GridError("%s: expected '- {axis: value, ...}'" % where)
            row = flow_map(body[1:], where)
            for axis, v in row.items():
                check_known("axis", axis, AXIS_NAMES, where)
                check_value(axis, v, "%s: %s" % (where, axis))
            rows.append(row)
        else:
            raise GridError("%s: indented line outside 'axes:' or 'rows:'" % where)
    ticks = DEFAULT_TICKS
    if "ticks" in top:
        try:
            ticks = int(top["ticks"])
        except ValueError:
            raise GridError("%s: ticks: '%s' is not an integer" % (path, top["ticks"]))
        if not 1000 <= ticks <= 600000:
            raise GridError("%s: ticks: %d is not in [1000, 600000]" % (path, ticks))
    if axes and rows:
        raise GridError("%s: give either 'axes:' (the full product) or 'rows:' (listed runs), not both" % path)
    if rows:
        runs = [{a: r.get(a, d) for a, d in AXES} for r in rows]
    elif axes:
        runs = [{}]
        for a, d in AXES:  # product, the first axis varying slowest
            runs = [dict(r, **{a: v}) for r in runs for v in axes.get(a, [d])]
    else:
        raise GridError("%s: no 'axes:' and no 'rows:'" % path)
    return ticks, runs


def slug(run, varied):
    parts = [run["scenario"]]
    for a in AXIS_NAMES[1:]:
        if a in varied:
            parts.append("%s=%s" % (a, run[a]))
    return re.sub(r"[^A-Za-z0-9._=+-]", "_", "_".join(parts))


def varied_axes(runs):
    return [a for a in AXIS_NAMES if len({r[a] for r in runs}) > 1]


def cmd_plan(grid, plan_tsv):
    ticks, runs = parse_grid(grid)
    varied = varied_axes(runs)
    with open(plan_tsv, "w") as f:
        f.write("\t".join(PLAN_COLUMNS) + "\n")
        for i, r in enumerate(runs):
            name = "%03d_%s" % (i, slug(r, varied))
            f.write("\t".join([str(i), name] + [r[a] for a in AXIS_NAMES] + [str(ticks)]) + "\n")
    print(len(runs))
    return 0


# ------------------------------------------------------------------------------------ planner config

def has_standup(path, depth=0):
    """Whether the dcm_planner config PATH (or a file it names with `base:`) has a `standup:` section."""
    with open(path) as f:
        text = f.read()
    if re.search(r"^standup:", text, re.M):
        return True
    m = re.search(r"^base:\s*(\S+)", text, re.M)
    return bool(m) and depth < 8 and has_standup(os.path.join(os.path.dirname(path), m.group(1)), depth + 1)


def cmd_planner_config(src, mode, dst):
    """Writes DST: SRC (as its `base:`) with standup.switch.mode set to MODE."""
    if mode not in ("dcm", "fixed_time"):
        raise GridError("planner-config: mode '%s' is not dcm or fixed_time" % mode)
    if not has_standup(src):
        raise GridError("planner-config: %s has no standup.switch.mode" % src)
    with open(dst, "w") as f:
        f.write("# standup_campaign.py: %s with standup.switch.mode = %s\n" % (src, mode))
        f.write("base: %s\nstandup:\n  switch:\n    mode: %s\n" % (os.path.abspath(src), mode))
    return 0


# ------------------------------------------------------------------------------------------- collect

def read_plan(out_dir):
    with open(os.path.join(out_dir, "plan.tsv")) as f:
        rows = list(csv.DictReader(f, delimiter="\t"))
    return rows


def number(v):
    try:
        x = float(v)
    except (TypeError, ValueError):
        return None
    return x if math.isfinite(x) else None


def cmd_collect(out_dir):
    plan = read_plan(out_dir)
    results, extra_fields = [], []
    for p in plan:
        run = os.path.join(out_dir, "runs", p["name"])
        row = {c: p[c] for c in PLAN_COLUMNS}
        exit_path = os.path.join(run, "launcher_exit")
        row["launcher_exit"] = open(exit_path).read().strip() if os.path.exists(exit_path) else "not_run"
        block = {}
        try:
            with open(os.path.join(run, "summary.json")) as f:
                summary = json.load(f)
            block = summary.get("standup", {}) or {}
            row["safe_mode_ticks"] = summary.get("safe_mode_ticks", "")
        except (OSError, ValueError):
            summary = None
        row["report_error"] = block.get("error", "" if summary is not None else "no summary.json")
        for k, v in block.items():
            if k != "error" and k not in STANDUP_FIELDS and k not in extra_fields:
                extra_fields.append(k)
        row.update({k: v for k, v in block.items() if k != "error"})
        row["run_dir"] = os.path.join("runs", p["name"])
        results.append(row)
    columns = (PLAN_COLUMNS + ["launcher_exit", "safe_mode_ticks"] + STANDUP_FIELDS + extra_fields +
               ["report_error", "run_dir"])

    def cell(v):
        return "" if v is None else report.show(v)

    csv_path = os.path.join(out_dir, "campaign.csv")
    with open(csv_path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(columns)
        for r in results:
            w.writerow([cell(r.get(c)) for c in columns])
    png = os.path.join(out_dir, "success_map.png")
    try:
        success_map(results, png)
    except Exception as e:  # the CSV is written; a plotting failure must not hide it
        print("standup_campaign: success map failed: %s" % e, file=sys.stderr)
        png = None
    n_ok = sum(1 for r in results if r.get("success") is True)
    print("standup_campaign: %d/%d runs stood up; %s%s" % (n_ok, len(results), csv_path,
                                                          (", " + png) if png else ""))
    return 0


def success_map(results, png):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    runs = [{a: r[a] for a in AXIS_NAMES} for r in results]
    varied = varied_axes(runs)
    panel_axes = ["scenario", "switch_mode"]
    others = [a for a in AXIS_NAMES if a not in panel_axes and a in varied]
    x_axis = "start_com_dx" if "start_com_dx" in others or not others else others[0]
    y_axes = [a for a in others if a != x_axis]
    panels = []
    for r in results:
        key = (r["scenario"], r["switch_mode"])
        if key not in panels:
            panels.append(key)

    def x_of(r):
        return number(r[x_axis])

    categorical_x = any(x_of(r) is None for r in results)
    x_labels = sorted({r[x_axis] for r in results}, key=lambda v: (number(v) is None, number(v) or 0, v))
    y_labels = sorted({", ".join("%s=%s" % (a, r[a]) for a in y_axes) for r in results}) if y_axes else []

    fig, axs = plt.subplots(1, len(panels), figsize=(5.2 * len(panels), 4.2), squeeze=False, sharey=True,
                            sharex=True)
    for ax, (scenario, mode) in zip(axs[0], panels):
        sel = [r for r in results if r["scenario"] == scenario and r["switch_mode"] == mode]
        for r in sel:
            x = x_labels.index(r[x_axis]) if categorical_x else x_of(r)
            if y_axes:
                y = y_labels.index(", ".join("%s=%s" % (a, r[a]) for a in y_axes))
            else:
                t = number(r.get("time_to_upright_s"))
                y = t if t is not None else 0.0
            launched = r["launcher_exit"] == "0"
            ok = r.get("success") is True
            if ok:
                ax.plot(x, y, "o", color="tab:green", ms=10)
            elif launched:
                ax.plot(x, y, "X", color="tab:red", ms=11)
            else:
                ax.plot(x, y, "s", color="0.5", ms=9)
            t = number(r.get("time_to_upright_s"))
            ts = number(r.get("switch_time_s"))
            label = []
            if ts is not None:
                label.append("sw %.2f" % ts)
            if t is not None and y_axes:
                label.append("up %.2f" % t)
            if label:
                ax.annotate(" ".join(label), (x, y), textcoords="offset points", xytext=(0, 9), ha="center",
                            fontsize=7)
        ax.set_title("%s, switch %s" % (scenario, mode))
        ax.set_xlabel(x_axis + (" [m]" if x_axis == "start_com_dx" else ""))
        if categorical_x:
            ax.set_xticks(range(len(x_labels)))
            ax.set_xticklabels(x_labels, rotation=30, fontsize=8)
        ax.grid(True, alpha=0.3)
    if not categorical_x:
        xs = [x_of(r) for r in results]
        pad = max(0.1 * (max(xs) - min(xs)), 0.01)
        axs[0][0].set_xlim(min(xs) - pad, max(xs) + pad)
    if y_axes:
        axs[0][0].set_yticks(range(len(y_labels)))
        axs[0][0].set_yticklabels(y_labels, fontsize=8)
        axs[0][0].set_ylim(-0.5, len(y_labels) - 0.5)
    else:
        axs[0][0].set_ylabel("time to upright and still [s] (failed: at 0)")
    from matplotlib.lines import Line2D
    handles = [Line2D([], [], ls="", marker="o", color="tab:green", ms=9, label="stood up"),
               Line2D([], [], ls="", marker="X", color="tab:red", ms=9, label="failed"),
               Line2D([], [], ls="", marker="s", color="0.5", ms=8, label="launch failed")]
    fig.legend(handles=handles, loc="upper right", fontsize=8)
    fig.suptitle("Stand-up campaign: success map (%d runs; labels: switch time, time to upright [s])"
                 % len(results), fontsize=10)
    fig.tight_layout(rect=(0, 0, 0.92, 0.94))
    fig.savefig(png, dpi=110)
    plt.close(fig)


def main(argv):
    try:
        if len(argv) == 4 and argv[1] == "plan":
            return cmd_plan(argv[2], argv[3])
        if len(argv) == 5 and argv[1] == "planner-config":
            return cmd_planner_config(argv[2], argv[3], argv[4])
        if len(argv) == 3 and argv[1] == "collect":
            return cmd_collect(argv[2])
    except (GridError, OSError) as e:
        print("standup_campaign: %s" % e, file=sys.stderr)
        return 2
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
