#!/usr/bin/python3
"""Pictures of a RoboTenis game in the simulation (the log and the JSON of `robotenis play`).

    plot_play.py LOG.csv SUMMARY.json --plots DIR [--max-serves N]
        DIR/serve_NNN.png  each serve in 3D in the table frame, with its top and side views
                           (NNN: the log's serve index; the first N serves, default 12)
        DIR/stats.png      return rate, misses by cause, prediction error against the time
                           before the hit, landing points, hit offset and landing error
    plot_play.py LOG.csv SUMMARY.json --animate F.gif [--animate-serves K] [--fps F]
        F.gif              the first K serves (default 3) in top and side view, in real time

Both --plots and --animate may be given together. The log has one row per control tick with the
columns of `robotenis play --log` (table frame T, SI units); the JSON is `robotenis play --json`.
The table, the net and the paddle are drawn with the default scene of SPEC section 10
(firmware/game/scene.hpp). Bad input (a missing file, column or field, a value that is not a
number) is reported on stderr naming the file, line and column, with exit status 2.

Run it with Debian's /usr/bin/python3 (python3-matplotlib, python3-numpy, python3-pil).
"""
import argparse
import json
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib import animation  # noqa: E402
from mpl_toolkits.mplot3d.art3d import Poly3DCollection  # noqa: E402

# The default scene (SPEC 10, firmware/game/scene.hpp), in the table frame T.
TABLE_HALF_L = 2.74 / 2  # X in [-1.37, 1.37]
TABLE_HALF_W = 1.525 / 2  # Y in [-0.7625, 0.7625], the surface at Z = 0
NET_H = 0.1525
NET_HALF_W = TABLE_HALF_W + 0.1525  # the net runs 0.1525 m past each side line
PADDLE_R = 0.075
PADDLE_TILT_DEG = 15.0  # the face normal in T is (cos 15 deg, 0, sin 15 deg): towards the opponent, tilted up

NUMBER_COLUMNS = ["t", "ball_x", "ball_y", "ball_z", "ball_vx", "ball_vy", "ball_vz", "ball_wx", "ball_wy",
                  "ball_wz", "est_x", "est_y", "est_z", "paddle_x", "paddle_y", "paddle_z", "serve"]
OPTIONAL_NUMBER_COLUMNS = {"est_x", "est_y", "est_z"}  # empty while the estimator is not tracking
COLUMNS = NUMBER_COLUMNS + ["event"]
EVENTS = {"", "serve", "bounce", "hit", "land_opponent", "land_own", "net", "miss"}
TERMINAL_EVENTS = {"land_opponent", "land_own", "net", "miss"}
MISS_CAUSES = ["late", "missed", "net", "out", "unreachable", "rejected"]

# How each event is marked: matplotlib marker, colour, size, legend label.
EVENT_STYLE = {
    "serve": ("^", "0.35", 7, "serve"),
    "bounce": ("o", "k", 5, "bounce"),
    "hit": ("*", "tab:red", 13, "hit"),
    "land_opponent": ("X", "tab:green", 9, "landing (opponent's half)"),
    "land_own": ("X", "tab:purple", 9, "landing (own half)"),
    "net": ("s", "tab:red", 7, "net"),
    "miss": ("x", "tab:red", 9, "miss"),
}
C_BALL, C_EST, C_PADDLE, C_AIM = "tab:orange", "tab:blue", "tab:green", "m"

PROG = "plot_play.py"


def fail(msg):
    print(f"{PROG}: error: {msg}", file=sys.stderr)
    sys.exit(2)


# ---------------------------------------------------------------- input


def _first_bad(path, name, strs, allow_empty, first_line):
    """Exits naming the first value of column `name` that is not a finite number; strs[0] is on
    line first_line of the file."""
    for i, s in enumerate(strs):
        if s.strip() == "" and allow_empty:
            continue
        try:
            v = float(s)
        except ValueError:
            v = None
        if v is None or (not math.isfinite(v) and not (allow_empty and math.isnan(v))):
            what = "is empty" if s.strip() == "" else f"'{s}' is not a number"
            fail(f"{path}:{first_line + i}: column '{name}': {what}")
    fail(f"{path}: column '{name}' does not hold numbers")


CHUNK_ROWS = 20000  # rows parsed at a time: the memory of a long log stays that of its arrays


def _parse_rows(path, header, lines, first_line, parts):
    """Appends the columns of `lines` (rows of the log from line first_line on) to `parts`."""
    n = len(header)
    for i, ln in enumerate(lines):
        if ln.count(",") != n - 1:
            fail(f"{path}:{first_line + i}: {ln.count(',') + 1} fields, the header has {n}")
    flat = ",".join(lines).split(",")  # the fields row by row; a column is every n-th
    for name in NUMBER_COLUMNS:
        strs = flat[header.index(name)::n]
        optional = name in OPTIONAL_NUMBER_COLUMNS
        try:
            v = np.array([float(x) if x.strip() else math.nan for x in strs] if optional else
                         [float(x) for x in strs], dtype=np.float64)
        except ValueError:
            _first_bad(path, name, strs, optional, first_line)
        bad = np.isinf(v) if optional else ~np.isfinite(v)
        if bad.any():
            _first_bad(path, name, strs, optional, first_line)
        parts[name].append(v)
    ev = [s.strip() for s in flat[header.index("event")::n]]
    for i, s in enumerate(ev):
        if s not in EVENTS:
            fail(f"{path}:{first_line + i}: column 'event': unknown event '{s}' "
                 f"(one of {', '.join(sorted(e for e in EVENTS if e))} or empty)")
    parts["event"].append(np.array(ev, dtype="<U13"))


def load_log(path):
    """The log as a dict: a float array per number column (est_* NaN where empty), 'serve' as
    int, 'event' as an array of str. Exits 2 naming the file, line and column of bad input."""
    parts = {name: [] for name in COLUMNS}
    try:
        with open(path, newline="") as f:
            first = f.readline()
            if not first.strip():
                fail(f"'{path}' is empty (not a robotenis play log)")
            header = [h.strip() for h in first.rstrip("\r\n").split(",")]
            missing = [c for c in COLUMNS if c not in header]
            if missing:
                fail(f"'{path}' is not a robotenis play log: no column {', '.join(repr(c) for c in missing)}")
            chunk, chunk_line, line_no, blank_at = [], 2, 1, None
            for ln in f:
                line_no += 1
                ln = ln.rstrip("\r\n")
                if not ln.strip():
                    blank_at = blank_at or line_no  # an error unless only blank lines follow
                    continue
                if blank_at:
                    fail(f"{path}:{blank_at}: an empty row")
                if not chunk:
                    chunk_line = line_no
                chunk.append(ln)
                if len(chunk) == CHUNK_ROWS:
                    _parse_rows(path, header, chunk, chunk_line, parts)
                    chunk = []
            if chunk:
                _parse_rows(path, header, chunk, chunk_line, parts)
    except (OSError, UnicodeDecodeError) as e:
        fail(f"cannot read log '{path}': {e}")
    if not parts["t"]:
        fail(f"'{path}' holds no rows after its header")
    d = {name: np.concatenate(parts[name]) for name in COLUMNS}
    serve = d["serve"]
    frac = np.nonzero(serve != np.round(serve))[0]
    if frac.size:
        fail(f"{path}:{frac[0] + 2}: column 'serve': {serve[frac[0]]} is not a serve index")
    d["serve"] = serve.astype(np.int64)
    back = np.nonzero(np.diff(d["t"]) < 0)[0]
    if back.size:
        fail(f"{path}:{back[0] + 3}: column 't': the time goes back ({d['t'][back[0] + 1]} after {d['t'][back[0]]})")
    return d


def _field(js, path, dotted, kind, nullable=False):
    """The field `dotted` (a.b.c) of the JSON, checked: kind 'number', 'list' or 'dict'."""
    v = js
    for part in dotted.split("."):
        if not isinstance(v, dict) or part not in v:
            fail(f"'{path}': no field '{dotted}' (not a robotenis play summary)")
        v = v[part]
    if v is None and nullable:
        return math.nan
    ok = {"number": lambda x: isinstance(x, (int, float)) and not isinstance(x, bool),
          "list": lambda x: isinstance(x, list), "dict": lambda x: isinstance(x, dict)}[kind]
    if not ok(v):
        fail(f"'{path}': field '{dotted}' is not a {kind}: {json.dumps(v)[:60]}")
    return float(v) if kind == "number" else v


def load_summary(path):
    """The JSON summary, with the fields the pictures use checked and normalised."""
    try:
        with open(path) as f:
            js = json.load(f)
    except (OSError, ValueError) as e:
        fail(f"cannot read summary '{path}': {e}")
    if not isinstance(js, dict):
        fail(f"'{path}' is not a robotenis play summary (not a JSON object)")
    s = {k: _field(js, path, k, "number") for k in ("serves", "reachable", "hits", "returns")}
    s["return_rate"] = _field(js, path, "return_rate", "number", nullable=True)
    s["misses"] = {c: _field(js, path, f"misses.{c}", "number") for c in MISS_CAUSES}
    for k in ("prediction_error_mm", "hit_offset_mm", "landing_error_mm"):
        s[k] = {q: _field(js, path, f"{k}.{q}", "number", nullable=True) for q in ("median", "p95")}
    for k in ("estimator_us_max", "planner_us_max", "peak_torque_Nm", "saturated_ticks", "overruns",
              "realtime_factor"):
        s[k] = js.get(k) if isinstance(js.get(k), (int, float)) else math.nan
    aim = _field(js, path, "aim_T", "list")
    if len(aim) != 3 or not all(isinstance(x, (int, float)) for x in aim):
        fail(f"'{path}': field 'aim_T' is not [x, y, z]: {json.dumps(aim)[:60]}")
    s["aim_T"] = np.array(aim, dtype=float)
    lead = []
    for i, e in enumerate(_field(js, path, "prediction_error_by_lead", "list")):
        lead.append([_field({"e": e}, path, "e.lead_ms", "number")] +
                    [_field({"e": e}, path, f"e.{k}", "number", nullable=True) for k in ("median_mm", "p95_mm", "n")])
    s["by_lead"] = np.array(lead, dtype=float).reshape(-1, 4)
    results = {}
    for i, r in enumerate(_field(js, path, "serve_results", "list")):
        where = f"serve_results[{i}]"
        if not isinstance(r, dict) or not isinstance(r.get("serve"), int) or not isinstance(r.get("outcome"), str):
            fail(f"'{path}': {where} has no integer 'serve' and text 'outcome'")
        land = r.get("landing")
        if land is not None and not (isinstance(land, list) and len(land) == 2 and
                                     all(isinstance(x, (int, float)) for x in land)):
            fail(f"'{path}': {where}.landing is not [x, y]: {json.dumps(land)[:60]}")
        results[r["serve"]] = r
    s["serve_results"] = results
    return s


# ---------------------------------------------------------------- helpers


def serve_windows(d):
    """[(serve index, first row, end row)] in the order of the log: from the serve's 'serve'
    event (or its first row) to 0.15 s after its last ending event (or its last row)."""
    out = []
    serve, ev, t = d["serve"], d["event"], d["t"]
    edges = np.nonzero(np.diff(serve))[0] + 1
    starts = np.concatenate([[0], edges])
    ends = np.concatenate([edges, [serve.size]])
    for a, b in zip(starts, ends):
        k = int(serve[a])
        if k < 0:
            continue  # before the first serve
        e = ev[a:b]
        s_rows = np.nonzero(e == "serve")[0]
        first = a + (int(s_rows[0]) if s_rows.size else 0)
        term = np.nonzero(np.isin(e, list(TERMINAL_EVENTS)))[0]
        last = b
        if term.size:
            t_end = t[a + term[-1]] + 0.15
            last = min(b, int(np.searchsorted(t, t_end, side="right")))
        if last - first >= 2:
            out.append((k, first, last))
    return out


def paddle_normal():
    a = math.radians(PADDLE_TILT_DEG)
    return np.array([math.cos(a), 0.0, math.sin(a)])


def hit_offsets_from_log(d):
    """The ball centre's distance from the paddle centre in the paddle plane at each 'hit' row
    [mm] (the default paddle tilt; the log's 1 ms resolution)."""
    rows = np.nonzero(d["event"] == "hit")[0]
    n = paddle_normal()
    r = np.stack([d["ball_" + a][rows] - d["paddle_" + a][rows] for a in "xyz"], axis=1)
    inplane = r - np.outer(r @ n, n)
    return 1000 * np.linalg.norm(inplane, axis=1)


def outcome_text(k, s, ev):
    r = s["serve_results"].get(k)
    if r is None:
        seen = [e for e in ev if e]
        return f"not in the summary; log events: {', '.join(seen) if seen else 'none'}"
    o = r["outcome"]
    txt = "returned" if o == "return" else f"missed ({o})"
    if not r.get("reachable", True):
        txt += ", not reachable"
    land = r.get("landing")
    if land is not None:
        err = 1000 * math.hypot(land[0] - s["aim_T"][0], land[1] - s["aim_T"][1])
        txt += f", landed at ({land[0]:.3f}, {land[1]:.3f}) m, {err:.0f} mm from the aim"
    return txt


def fmt(v, unit="", digits=1):
    return "n/a" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{digits}f}{unit}"


def save(fig, path, dpi=100):
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    print(f"  {path}")


# ---------------------------------------------------------------- one serve


def draw_table_3d(ax):
    L, W = TABLE_HALF_L, TABLE_HALF_W
    top = [[(-L, -W, 0), (L, -W, 0), (L, W, 0), (-L, W, 0)]]
    ax.add_collection3d(Poly3DCollection(top, facecolor="tab:blue", alpha=0.12, edgecolor="navy", lw=1))
    ax.plot([-L, L], [0, 0], [0, 0], color="navy", lw=0.5, alpha=0.5)  # the centre line
    net = [[(0, -NET_HALF_W, 0), (0, NET_HALF_W, 0), (0, NET_HALF_W, NET_H), (0, -NET_HALF_W, NET_H)]]
    ax.add_collection3d(Poly3DCollection(net, facecolor="0.5", alpha=0.35, edgecolor="0.3", lw=1))


def draw_table_2d(ax, view):
    L, W = TABLE_HALF_L, TABLE_HALF_W
    if view == "top":
        ax.add_patch(plt.Rectangle((-L, -W), 2 * L, 2 * W, facecolor="tab:blue", alpha=0.12, edgecolor="navy"))
        ax.plot([-L, L], [0, 0], color="navy", lw=0.5, alpha=0.5)
        ax.plot([0, 0], [-NET_HALF_W, NET_HALF_W], color="0.3", lw=2)
    else:
        ax.plot([-L, L], [0, 0], color="navy", lw=3, solid_capstyle="butt")
        ax.plot([0, 0], [0, NET_H], color="0.3", lw=2)


def paddle_disc(centre, n_pts=40):
    n = paddle_normal()
    u = np.array([0.0, 1.0, 0.0])
    v = np.cross(n, u)
    a = np.linspace(0, 2 * np.pi, n_pts)
    return centre[None, :] + PADDLE_R * (np.outer(np.cos(a), u) + np.outer(np.sin(a), v))


def plot_serve(d, s, k, a, b, path):
    ball = np.stack([d["ball_" + c][a:b] for c in "xyz"], axis=1)
    est = np.stack([d["est_" + c][a:b] for c in "xyz"], axis=1)
    pad = np.stack([d["paddle_" + c][a:b] for c in "xyz"], axis=1)
    ev = d["event"][a:b]
    aim = s["aim_T"]
    has_est = np.isfinite(est).all(axis=1).any()

    # Equal aspect: limits over the table and the paths, the 3D box and the views in their proportions.
    pts = np.concatenate([ball, pad, est[np.isfinite(est).all(axis=1)], aim[None, :],
                          [[-TABLE_HALF_L, -NET_HALF_W, 0], [TABLE_HALF_L, NET_HALF_W, NET_H]]])
    lo, hi = pts.min(axis=0) - 0.05, pts.max(axis=0) + 0.05
    span = hi - lo

    fig = plt.figure(figsize=(14, 6.6))
    ax3 = fig.add_axes([-0.05, -0.02, 0.68, 0.96], projection="3d")
    gs = fig.add_gridspec(2, 1, height_ratios=[span[1], max(span[2], 0.3 * span[1])], left=0.665, right=0.985,
                          top=0.88, bottom=0.09, hspace=0.25)
    axt = fig.add_subplot(gs[0])
    axs = fig.add_subplot(gs[1], sharex=axt)

    draw_table_3d(ax3)
    ax3.plot(*ball.T, color=C_BALL, lw=1.6, label="ball (true)")
    if has_est:
        ax3.plot(*est.T, color=C_EST, lw=1.2, ls="--", label="ball (estimate)")
    ax3.plot(*pad.T, color=C_PADDLE, lw=1.6, label="paddle centre")
    for view, ax, (i, j) in (("top", axt, (0, 1)), ("side", axs, (0, 2))):
        draw_table_2d(ax, view)
        ax.plot(ball[:, i], ball[:, j], color=C_BALL, lw=1.4)
        if has_est:
            ax.plot(est[:, i], est[:, j], color=C_EST, lw=1.0, ls="--")
        ax.plot(pad[:, i], pad[:, j], color=C_PADDLE, lw=1.4)
        ax.plot(aim[i], aim[j], "P", color=C_AIM, ms=9)

    for name, (m, c, ms, label) in EVENT_STYLE.items():
        rows = np.nonzero(ev == name)[0]
        if not rows.size:
            continue
        p = ball[rows]
        ax3.plot(p[:, 0], p[:, 1], p[:, 2], m, color=c, ms=ms, ls="none", label=label)
        axt.plot(p[:, 0], p[:, 1], m, color=c, ms=ms, ls="none")
        axs.plot(p[:, 0], p[:, 2], m, color=c, ms=ms, ls="none")
        if name == "hit":
            disc = paddle_disc(pad[rows[0]])
            ax3.plot(*disc.T, color=C_PADDLE, lw=1)
            axt.plot(disc[:, 0], disc[:, 1], color=C_PADDLE, lw=1)
            axs.plot(disc[:, 0], disc[:, 2], color=C_PADDLE, lw=1)
    ax3.plot([aim[0]], [aim[1]], [aim[2]], "P", color=C_AIM, ms=9, ls="none", label="aim point")

    ax3.set_xlim(lo[0], hi[0])
    ax3.set_ylim(lo[1], hi[1])
    ax3.set_zlim(lo[2], hi[2])
    ax3.set_box_aspect(span, zoom=1.2)
    ax3.view_init(elev=24, azim=-58)
    ax3.set(xlabel="X [m]", ylabel="Y [m]")  # no Z label: it would fall on the top view (the side view has Z)
    ax3.legend(loc="upper left", fontsize=8, framealpha=0.8)

    axt.set_xlim(lo[0], hi[0])
    axt.set_ylim(lo[1], hi[1])
    axt.set_aspect("equal")
    axt.set(ylabel="Y [m]", title="top view")
    axt.tick_params(labelbottom=False)
    axs.set_xlim(lo[0], hi[0])
    axs.set_ylim(lo[2], hi[2])
    axs.set_aspect("equal")
    axs.set(xlabel="X [m]", ylabel="Z [m]", title="side view")
    for ax in (axt, axs):
        ax.grid(alpha=0.3)
    fig.suptitle(f"Serve {k}: {outcome_text(k, s, ev)}", fontsize=11)
    save(fig, path)


# ---------------------------------------------------------------- statistics


def ecdf(ax, values, median, p95, colour, xlabel, title):
    v = np.sort(np.asarray(values, dtype=float))
    v = v[np.isfinite(v)]
    if v.size:
        ax.step(np.concatenate([[0.0], v]), np.arange(v.size + 1) / v.size, where="post", color=colour, lw=1.5,
                label=f"ECDF, {v.size} serve{'s' if v.size != 1 else ''}")
        ax.hist(v, bins=min(20, max(5, v.size // 3)), density=False, weights=np.full(v.size, 1.0 / v.size),
                color=colour, alpha=0.25, label="histogram (fraction)")
    else:
        ax.text(0.5, 0.5, "no data", ha="center", va="center", transform=ax.transAxes, color="0.4")
    for q, val, ls in (("median", median, "--"), ("p95", p95, ":")):
        if not math.isnan(val):
            ax.axvline(val, color="k", ls=ls, lw=1, label=f"JSON {q} {val:.1f} mm")
    ax.set(xlabel=xlabel, ylabel="fraction of serves", title=title, ylim=(0, 1.05))
    ax.grid(alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=7, loc="lower right")


def plot_stats(d, s, path):
    fig, axes = plt.subplots(2, 3, figsize=(15, 8.5))
    (a_out, a_pred, a_land), (a_hit, a_lerr, a_text) = axes

    names = ["returns"] + MISS_CAUSES
    vals = [s["returns"]] + [s["misses"][c] for c in MISS_CAUSES]
    colours = ["tab:green"] + ["tab:red"] * len(MISS_CAUSES)
    bars = a_out.bar(names, vals, color=colours)
    a_out.bar_label(bars, fmt="%d", fontsize=8)
    a_out.set_xticks(range(len(names)), names, rotation=30, ha="right")
    a_out.set(ylabel="serves", title=f"Return rate {fmt(100 * s['return_rate'], ' %')} of the reachable serves\n"
              f"(returns {s['returns']:.0f} / reachable {s['reachable']:.0f}; serves {s['serves']:.0f}, "
              f"hits {s['hits']:.0f})")
    a_out.grid(alpha=0.3, axis="y")

    bl = s["by_lead"]
    if bl.size:
        bl = bl[np.argsort(bl[:, 0])]
        a_pred.plot(bl[:, 0], bl[:, 1], "o-", ms=4, label="median")
        a_pred.plot(bl[:, 0], bl[:, 2], "s--", ms=4, label="p95")
        a_pred.invert_xaxis()  # the hit on the right
        a_pred.legend(fontsize=8)
    else:
        a_pred.text(0.5, 0.5, "no data", ha="center", va="center", transform=a_pred.transAxes, color="0.4")
        a_pred.set_xlim(300, 0)
    a_pred.axvline(100, color="0.5", lw=0.8, ls=":")
    a_pred.set(xlabel="time before the hit [ms]", ylabel="prediction error at the hit [mm]",
               title=f"Prediction error (100 ms before the hit: median "
               f"{fmt(s['prediction_error_mm']['median'], ' mm')}, p95 {fmt(s['prediction_error_mm']['p95'], ' mm')})")
    a_pred.grid(alpha=0.3)

    aim = s["aim_T"]
    land = [(r["landing"], r["outcome"]) for r in s["serve_results"].values() if r.get("landing") is not None]
    draw_table_2d(a_land, "top")
    for outcome, c in (("return", "tab:green"), (None, "tab:red")):
        pts = np.array([p for p, o in land if (o == "return") == (outcome == "return")]).reshape(-1, 2)
        if pts.size:
            a_land.plot(pts[:, 0], pts[:, 1], "x", color=c, ms=6, ls="none",
                        label="returns" if outcome else "other landings")
    a_land.plot(aim[0], aim[1], "P", color=C_AIM, ms=10, ls="none", label="aim point")
    a_land.set_aspect("equal")
    a_land.set(xlabel="X [m]", ylabel="Y [m]", title="Landing points (table frame, top view)",
               xlim=(-TABLE_HALF_L - 0.1, TABLE_HALF_L + 0.3), ylim=(-NET_HALF_W - 0.1, NET_HALF_W + 0.1))
    a_land.legend(fontsize=7, loc="upper left")
    a_land.grid(alpha=0.3)

    per_serve = [r.get("hit_offset_mm") for r in s["serve_results"].values()]
    if per_serve and all(isinstance(v, (int, float)) for v in per_serve if v is not None) and \
            any(v is not None for v in per_serve):
        offsets, src = [v for v in per_serve if v is not None], "serve_results"
    else:
        offsets, src = hit_offsets_from_log(d), "the log's hit rows"
    ecdf(a_hit, offsets, s["hit_offset_mm"]["median"], s["hit_offset_mm"]["p95"], "tab:purple",
         "ball centre from the paddle centre, in the paddle plane [mm]", f"Hit offset (from {src})")

    lerr = [1000 * math.hypot(r["landing"][0] - aim[0], r["landing"][1] - aim[1])
            for r in s["serve_results"].values() if r.get("landing") is not None and r["outcome"] == "return"]
    ecdf(a_lerr, lerr, s["landing_error_mm"]["median"], s["landing_error_mm"]["p95"], "tab:green",
         "landing point from the aim point [mm]", "Landing error of the returns")

    a_text.axis("off")
    lines = [
        ("serves / reachable / hits / returns", f"{s['serves']:.0f} / {s['reachable']:.0f} / {s['hits']:.0f} / "
                                                f"{s['returns']:.0f}"),
        ("misses", ", ".join(f"{c} {s['misses'][c]:.0f}" for c in MISS_CAUSES)),
        ("estimator worst time", fmt(s["estimator_us_max"], " µs")),
        ("planner worst time", fmt(s["planner_us_max"], " µs")),
        ("peak torque", fmt(s["peak_torque_Nm"], " N m", 2)),
        ("saturated ticks / overruns", f"{fmt(s['saturated_ticks'], '', 0)} / {fmt(s['overruns'], '', 0)}"),
        ("real-time factor", fmt(s["realtime_factor"], " x")),
        ("aim point", f"({aim[0]:.3f}, {aim[1]:.3f}, {aim[2]:.3f}) m"),
    ]
    for i, (k, v) in enumerate(lines):
        a_text.text(0.0, 0.95 - 0.11 * i, k, fontsize=9, color="0.3", transform=a_text.transAxes, va="top")
        a_text.text(0.0, 0.95 - 0.11 * i - 0.045, v, fontsize=9, transform=a_text.transAxes, va="top", wrap=True)
    fig.suptitle("RoboTenis play: statistics", fontsize=12)
    fig.tight_layout()
    save(fig, path)


# ---------------------------------------------------------------- animation


class PalettePillowWriter(animation.PillowWriter):
    """Matplotlib's Pillow writer that takes each frame from the canvas as it was last drawn (no
    second drawing through savefig) and reduces it at once to the first frame's palette: a quarter
    of the memory, no colour flicker between frames, and a smaller GIF."""

    def setup(self, fig, outfile, dpi=None):
        super().setup(fig, outfile, dpi=fig.dpi)
        self._palette = None

    def grab_frame(self, **savefig_kwargs):
        from PIL import Image
        w, h = self.fig.canvas.get_width_height()
        im = Image.frombuffer("RGBA", (w, h), self.fig.canvas.buffer_rgba(), "raw", "RGBA", 0, 1).convert("RGB")
        if self._palette is None:
            self._palette = im.quantize(colors=64, method=Image.Quantize.MEDIANCUT)
            im = self._palette
        else:
            im = im.quantize(palette=self._palette, dither=Image.Dither.NONE)
        self._frames.append(im)

    def finish(self):
        # The frame delay rounded to the GIF's 10 ms steps (the base class truncates 1000 / fps).
        self._frames[0].save(self.outfile, save_all=True, append_images=self._frames[1:],
                             duration=10 * int(round(100.0 / self.fps)), loop=0)


def animate(d, s, path, n_serves, fps):
    """The first n_serves serves in top and side view, in real time at about fps frames a second.
    The still parts (table, axes, legend) are drawn once; each frame redraws only the ball, the
    estimate, the paddle, the events so far and the clock over them."""
    windows = serve_windows(d)[:n_serves]
    if not windows:
        fail("the log holds no serve to animate")
    step_ms = max(20, int(round(100.0 / fps)) * 10)  # GIF delays are in 10 ms steps
    frames = []  # (serve, first row of the serve, row)
    for k, a, b in windows:
        ts = np.arange(d["t"][a], d["t"][b - 1] + 1e-9, step_ms / 1000.0)
        rows = np.minimum(np.searchsorted(d["t"][a:b], ts, side="left") + a, b - 1)
        frames += [(k, a, int(r)) for r in rows]
    P = {c: np.stack([d[f"{c}_{a}"] for a in "xyz"], axis=1) for c in ("ball", "est", "paddle")}

    y_lim, z_lim = (-NET_HALF_W - 0.05, NET_HALF_W + 0.05), (-0.1, 0.75)
    # Both views at the same scale: heights in proportion to the ranges they show.
    fig, (axt, axs) = plt.subplots(2, 1, figsize=(6.4, 5.2), dpi=80, sharex=True,
                                   gridspec_kw={"height_ratios": [y_lim[1] - y_lim[0], z_lim[1] - z_lim[0]]})
    shown = [f[2] for f in frames]
    x_lo = min(-1.9, float(np.nanmin(P["paddle"][shown, 0])) - 0.1)
    for ax, view, ylim in ((axt, "top", y_lim), (axs, "side", z_lim)):
        draw_table_2d(ax, view)
        ax.set_xlim(x_lo, TABLE_HALF_L + 0.35)
        ax.set_ylim(*ylim)
        ax.set_aspect("equal")
        ax.grid(alpha=0.25)
    axt.set(ylabel="Y [m]")
    axs.set(xlabel="X [m]", ylabel="Z [m]")
    aim = s["aim_T"]
    art = {}
    for ax, (i, j), key in ((axt, (0, 1), "t"), (axs, (0, 2), "s")):
        ax.plot(aim[i], aim[j], "P", color=C_AIM, ms=8, label="aim")
        art["trail" + key], = ax.plot([], [], color=C_BALL, lw=1.2, alpha=0.6)
        art["est" + key], = ax.plot([], [], "o", mfc="none", mec=C_EST, ms=9, mew=1.5, label="estimate")
        art["ball" + key], = ax.plot([], [], "o", color=C_BALL, ms=6, label="ball")
        art["pad" + key], = ax.plot([], [], color=C_PADDLE, lw=4, solid_capstyle="round", label="paddle")
        art["ev" + key] = {e: ax.plot([], [], m, color=c, ms=ms, ls="none", label=lab)[0]
                           for e, (m, c, ms, lab) in EVENT_STYLE.items()}
    # Every colour is in the legend, so in the first frame, whose palette the whole GIF uses.
    axt.legend(handles=[art["ballt"], art["estt"], art["padt"]] + list(art["evt"].values()),
               fontsize=6, ncol=5, loc="lower center", bbox_to_anchor=(0.5, 1.0), frameon=False)
    clock = axs.text(0.99, 0.96, "", transform=axs.transAxes, ha="right", va="top", fontsize=8)
    moving = [clock] + [a for key, a in art.items() if not key.startswith("ev")] + \
        [line for key in ("evt", "evs") for line in art[key].values()]
    for a in moving:
        a.set_animated(True)
    fig.tight_layout()
    dt = float(np.median(np.diff(d["t"]))) if d["t"].size > 1 else 1e-3
    trail_rows = max(1, int(round(0.15 / max(dt, 1e-4))))
    half = {"t": np.array([0.0, PADDLE_R, 0.0]),  # the paddle's half chord in the top view
            "s": PADDLE_R * np.cross(paddle_normal(), [0.0, 1.0, 0.0])}  # and in the side view

    def update(f):
        k, a, r = frames[f]
        lo = max(a, r - trail_rows)
        ev = d["event"][a:r + 1]
        for key, (i, j) in (("t", (0, 1)), ("s", (0, 2))):
            art["trail" + key].set_data(P["ball"][lo:r + 1, i], P["ball"][lo:r + 1, j])
            art["ball" + key].set_data([P["ball"][r, i]], [P["ball"][r, j]])
            e = P["est"][r]
            art["est" + key].set_data(([e[i]], [e[j]]) if np.isfinite(e).all() else ([], []))
            c, h = P["paddle"][r], half[key]
            art["pad" + key].set_data([c[i] - h[i], c[i] + h[i]], [c[j] - h[j], c[j] + h[j]])
            for name, line in art["ev" + key].items():
                rows = np.nonzero(ev == name)[0] + a
                line.set_data(P["ball"][rows, i], P["ball"][rows, j])
        clock.set_text(f"serve {k}   t = {d['t'][r] - d['t'][a]:.2f} s")

    writer = PalettePillowWriter(fps=1000.0 / step_ms)
    try:
        with writer.saving(fig, path, dpi=fig.dpi):
            fig.canvas.draw()
            still = fig.canvas.copy_from_bbox(fig.bbox)
            for f in range(len(frames)):
                fig.canvas.restore_region(still)
                update(f)
                for a in moving:
                    a.axes.draw_artist(a)
                writer.grab_frame()
    except (OSError, ValueError) as e:
        fail(f"cannot write the animation '{path}': {e}")
    plt.close(fig)
    print(f"  {path} ({len(frames)} frames, {step_ms} ms each)")


# ---------------------------------------------------------------- main


def main(argv):
    p = argparse.ArgumentParser(prog=PROG, description="Pictures of a robotenis play run.")
    p.add_argument("log", metavar="LOG.csv", help="the log of `robotenis play --log`")
    p.add_argument("summary", metavar="SUMMARY.json", help="the JSON of `robotenis play --json`")
    p.add_argument("--plots", metavar="DIR", help="write serve_NNN.png and stats.png into DIR")
    p.add_argument("--max-serves", type=int, default=12, metavar="N",
                   help="plot the first N serves (default 12; 0: none)")
    p.add_argument("--animate", metavar="F.gif", help="write an animation of the first serves to F.gif")
    p.add_argument("--animate-serves", type=int, default=3, metavar="K", help="serves in the animation (default 3)")
    p.add_argument("--fps", type=float, default=33.3,
                   help="frames per second of the animation, in real time (default 33.3; GIF delays "
                        "are rounded to 10 ms)")
    args = p.parse_args(argv[1:])  # argparse exits 2 on a bad option
    if not args.plots and not args.animate:
        p.error("nothing to do: give --plots DIR and/or --animate F.gif")
    if args.max_serves < 0 or args.animate_serves < 1 or not 1 <= args.fps <= 50:
        p.error("--max-serves must be >= 0, --animate-serves >= 1, --fps in [1, 50]")
    d = load_log(args.log)
    s = load_summary(args.summary)
    if args.plots:
        try:
            os.makedirs(args.plots, exist_ok=True)
        except OSError as e:
            fail(f"--plots: cannot create '{args.plots}': {e}")
        for k, a, b in serve_windows(d)[:args.max_serves]:
            plot_serve(d, s, k, a, b, os.path.join(args.plots, f"serve_{k:03d}.png"))
        plot_stats(d, s, os.path.join(args.plots, "stats.png"))
    if args.animate:
        folder = os.path.dirname(os.path.abspath(args.animate))
        if not os.path.isdir(folder) or not os.access(folder, os.W_OK):
            fail(f"--animate: '{folder}' is not a writable folder")
        animate(d, s, args.animate, args.animate_serves, args.fps)


if __name__ == "__main__":
    main(sys.argv)
