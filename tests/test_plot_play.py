#!/usr/bin/python3
"""tools/plot_play.py on a synthetic two-serve play log: the pictures exist and hold an image,
and bad input is refused with exit status 2 naming the file's column and line.

    tests/test_plot_play.py [--tool tools/plot_play.py] [--out DIR] [unittest options]

The log is made here, not by `robotenis play`: drag-free parabolas between a serve, a table
bounce, a hit and a landing (serve 0, a return) or a ball that passes the robot (serve 1, late),
a paddle that moves to the hit point and back, and an estimate with noise and dropouts.
"""
import argparse
import csv
import json
import math
import os
import random
import shutil
import subprocess
import sys
import tempfile
import time
import unittest

try:
    from PIL import Image
except ImportError:  # the shell's python3 may not be Debian's, which has python3-pil
    if os.path.exists("/usr/bin/python3") and os.path.realpath(sys.executable) != os.path.realpath("/usr/bin/python3"):
        os.execv("/usr/bin/python3", ["/usr/bin/python3"] + sys.argv)
    raise

HERE = os.path.dirname(os.path.abspath(__file__))
COLUMNS = ["t", "ball_x", "ball_y", "ball_z", "ball_vx", "ball_vy", "ball_vz", "ball_wx", "ball_wy", "ball_wz",
           "est_x", "est_y", "est_z", "paddle_x", "paddle_y", "paddle_z", "serve", "event"]
G = 9.81
DT = 0.001
READY_PADDLE_T = (-1.37, 0.0, 0.25)  # the paddle centre with the platform at the ready point
AIM = [0.685, 0.0, 0.0]


def launch(p0, p1, T):
    """The drag-free velocity that takes the ball from p0 to p1 in T seconds."""
    return [(p1[0] - p0[0]) / T, (p1[1] - p0[1]) / T, (p1[2] - p0[2]) / T + 0.5 * G * T]


def at(p0, v0, s):
    return [p0[0] + v0[0] * s, p0[1] + v0[1] * s, p0[2] + v0[2] * s - 0.5 * G * s * s], \
           [v0[0], v0[1], v0[2] - G * s]


def smooth(a, b, u):
    u = min(max(u, 0.0), 1.0)
    w = 0.5 - 0.5 * math.cos(math.pi * u)
    return [a[i] + (b[i] - a[i]) * w for i in range(3)]


def make_serve(k, t0, returned, rng):
    """The rows of one serve starting at time t0: 0.05 s of waiting, the serve, the flight."""
    rows = []
    launcher = [1.60, 0.05 - 0.1 * k, 0.25]
    bounce = [-0.70, 0.02 * k, 0.0]
    T1 = 0.45
    v0 = launch(launcher, bounce, T1)
    _, vb = at(launcher, v0, T1)
    v_after = [vb[0], vb[1], -0.9 * vb[2]]
    hit_x = -1.40
    s_hit = (hit_x - bounce[0]) / v_after[0]
    p_hit, _ = at(bounce, v_after, s_hit)
    landing = [0.60, 0.10, 0.0]
    T3 = 0.5
    v_ret = launch(p_hit, landing, T3)
    t_serve = t0 + 0.05
    t_bounce = t_serve + T1
    t_hit = t_bounce + s_hit
    t_land = t_hit + T3
    spin = [0.0, 2 * math.pi * (10 - 20 * k), 0.0]
    paddle_goal = [p_hit[0] - 0.022, p_hit[1], p_hit[2] - 0.005] if returned else \
        [READY_PADDLE_T[0], p_hit[1] * 0.3, READY_PADDLE_T[2] - 0.05]
    t_end = (t_land + 0.3) if returned else (t_hit + 0.35)
    n = int(round((t_end - t0) / DT))
    events = {int(round((t_serve - t0) / DT)): "serve", int(round((t_bounce - t0) / DT)): "bounce"}
    if returned:
        events[int(round((t_hit - t0) / DT))] = "hit"
        events[int(round((t_land - t0) / DT))] = "land_opponent"
    else:
        events[int(round((t_hit + 0.2 - t0) / DT))] = "miss"
    for i in range(n):
        t = t0 + i * DT
        if t < t_serve:
            p, v = list(launcher), [0.0, 0.0, 0.0]
        elif t < t_bounce:
            p, v = at(launcher, v0, t - t_serve)
        elif t < t_hit or not returned:
            p, v = at(bounce, v_after, t - t_bounce)
        elif t < t_land:
            p, v = at(p_hit, v_ret, t - t_hit)
        else:
            p, v = at(landing, [v_ret[0], v_ret[1], -0.9 * (v_ret[2] - G * T3)], t - t_land)
        tracking = t_serve + 0.08 < t < t_hit and rng.random() > 0.02
        est = [p[j] + rng.gauss(0.0, 0.003) for j in range(3)] if tracking else None
        if t < t_hit - 0.25:
            pad = smooth(READY_PADDLE_T, paddle_goal, (t - (t_hit - 0.45)) / 0.2)
        elif t <= t_hit:
            pad = smooth(READY_PADDLE_T, paddle_goal, (t - (t_hit - 0.25)) / 0.25)
        else:
            pad = smooth(paddle_goal, READY_PADDLE_T, (t - t_hit) / 0.3)
        row = [f"{t:.3f}"] + [f"{x:.6f}" for x in p + v + spin]
        row += [f"{x:.6f}" for x in est] if est else ["", "", ""]
        row += [f"{x:.6f}" for x in pad] + [str(k), events.get(i, "")]
        rows.append(row)
    result = {"serve": k, "reachable": True, "outcome": "return" if returned else "late",
              "hit_t": round(t_hit, 3) if returned else None, "landing": landing[:2] if returned else None}
    return rows, t0 + n * DT, result


def make_play(directory, seed=9):
    """Writes play.csv and play.json (two serves) into `directory`; returns their paths."""
    rng = random.Random(seed)
    rows, results, t = [], [], 0.0
    for k, returned in enumerate((True, False)):
        r, t, res = make_serve(k, t, returned, rng)
        rows += r
        results.append(res)
    log = os.path.join(directory, "play.csv")
    with open(log, "w", newline="") as f:
        w = csv.writer(f, lineterminator="\n")
        w.writerow(COLUMNS)
        w.writerows(rows)
    lead = [{"lead_ms": ms, "median_mm": 1.0 + 0.05 * ms, "p95_mm": 3.0 + 0.12 * ms, "n": 1}
            for ms in range(0, 301, 20)]
    summary = {
        "serves": 2, "reachable": 2, "hits": 1, "returns": 1, "return_rate": 0.5,
        "misses": {"late": 1, "missed": 0, "net": 0, "out": 0, "unreachable": 0, "rejected": 0},
        "prediction_error_mm": {"median": 6.0, "p95": 15.0}, "hit_offset_mm": {"median": 5.0, "p95": 5.0},
        "landing_error_mm": {"median": 131.2, "p95": 131.2}, "estimator_us_max": 21.5, "planner_us_max": 380.0,
        "peak_torque_Nm": 12.3, "saturated_ticks": 0, "overruns": 0, "realtime_factor": 64.0, "aim_T": AIM,
        "prediction_error_by_lead": lead, "serve_results": results,
    }
    js = os.path.join(directory, "play.json")
    with open(js, "w") as f:
        json.dump(summary, f, indent=2)
    return log, js, len(rows)


class PlotPlay(unittest.TestCase):
    tool = os.path.join(HERE, "..", "tools", "plot_play.py")
    out = None

    @classmethod
    def setUpClass(cls):
        cls.tmp = cls.out or tempfile.mkdtemp(prefix="plot_play_")
        os.makedirs(cls.tmp, exist_ok=True)
        cls.log, cls.json, cls.n_rows = make_play(cls.tmp)
        cls.plots = os.path.join(cls.tmp, "plots")
        for sub in ("plots", "one"):  # the folders whose listing is checked
            shutil.rmtree(os.path.join(cls.tmp, sub), ignore_errors=True)
        cls.gif = os.path.join(cls.tmp, "rally.gif")
        start = time.monotonic()
        cls.run_ok = cls.run_tool(cls.log, cls.json, "--plots", cls.plots, "--animate", cls.gif)
        print(f"plot_play.py: {cls.n_rows} log rows, plots and animation in {time.monotonic() - start:.1f} s",
              file=sys.stderr)

    @classmethod
    def tearDownClass(cls):
        if cls.out is None:
            shutil.rmtree(cls.tmp, ignore_errors=True)

    @classmethod
    def run_tool(cls, *args):
        return subprocess.run([sys.executable, cls.tool] + list(args), capture_output=True, text=True, timeout=240)

    def bad_input(self, log_lines=None, summary=None):
        """Runs the tool on an altered copy of the log (a list of lines) or of the JSON (a dict)."""
        log, js = self.log, self.json
        if log_lines is not None:
            log = os.path.join(self.tmp, "bad.csv")
            with open(log, "w") as f:
                f.write("\n".join(log_lines) + "\n")
        if summary is not None:
            js = os.path.join(self.tmp, "bad.json")
            with open(js, "w") as f:
                json.dump(summary, f)
        return self.run_tool(log, js, "--plots", os.path.join(self.tmp, "bad_plots"))

    def log_lines(self):
        with open(self.log) as f:
            return f.read().splitlines()

    def check_image(self, path, min_kb, min_size):
        self.assertTrue(os.path.isfile(path), f"{path} was not written")
        self.assertGreater(os.path.getsize(path), min_kb * 1024, f"{path} is too small to hold a picture")
        with Image.open(path) as im:
            im.load()
            self.assertGreaterEqual(im.size[0], min_size[0])
            self.assertGreaterEqual(im.size[1], min_size[1])
            colours = im.convert("RGB").getcolors(maxcolors=1 << 20)
            self.assertGreater(len(colours), 16, f"{path} is nearly blank")

    def test_pictures(self):
        self.assertEqual(self.run_ok.returncode, 0, self.run_ok.stderr)
        self.assertEqual(sorted(os.listdir(self.plots)), ["serve_000.png", "serve_001.png", "stats.png"])
        for name in ("serve_000.png", "serve_001.png"):
            self.check_image(os.path.join(self.plots, name), 60, (1000, 600))
        self.check_image(os.path.join(self.plots, "stats.png"), 60, (1200, 700))

    def test_animation(self):
        self.assertEqual(self.run_ok.returncode, 0, self.run_ok.stderr)
        self.check_image(self.gif, 50, (400, 300))
        self.assertLess(os.path.getsize(self.gif), 5 * 1024 * 1024)
        with Image.open(self.gif) as im:
            self.assertEqual(im.format, "GIF")
            # Both serves, from the serve to 0.15 s after the landing or the miss, at 30 ms a frame.
            self.assertGreater(im.n_frames, 60)
            self.assertEqual(im.info.get("duration"), 30)
            im.seek(im.n_frames - 1)
            im.load()

    def test_max_serves(self):
        out = os.path.join(self.tmp, "one")
        r = self.run_tool(self.log, self.json, "--plots", out, "--max-serves", "1")
        self.assertEqual(r.returncode, 0, r.stderr)
        self.assertEqual(sorted(os.listdir(out)), ["serve_000.png", "stats.png"])

    def test_missing_column(self):
        lines = self.log_lines()
        col = COLUMNS.index("paddle_z")
        r = self.bad_input([",".join(c for i, c in enumerate(ln.split(",")) if i != col) for ln in lines])
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("no column 'paddle_z'", r.stderr)
        self.assertIn("bad.csv", r.stderr)

    def test_not_a_number(self):
        lines = self.log_lines()
        fields = lines[400].split(",")
        fields[COLUMNS.index("ball_vy")] = "fast"
        lines[400] = ",".join(fields)
        r = self.bad_input(lines)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("bad.csv:401: column 'ball_vy': 'fast' is not a number", r.stderr)

    def test_empty_required_value(self):
        lines = self.log_lines()
        fields = lines[1234].split(",")
        fields[COLUMNS.index("t")] = ""
        lines[1234] = ",".join(fields)
        r = self.bad_input(lines)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("bad.csv:1235: column 't': is empty", r.stderr)

    def test_short_row_empty_row_unknown_event(self):
        lines = self.log_lines()
        r = self.bad_input(lines[:10] + [lines[10].rsplit(",", 2)[0]] + lines[11:])
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("bad.csv:11: 16 fields, the header has 18", r.stderr)
        r = self.bad_input(lines[:30] + [""] + lines[30:])
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("bad.csv:31: an empty row", r.stderr)
        lines[20] = lines[20].rsplit(",", 1)[0] + ",smash"
        r = self.bad_input(lines)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("bad.csv:21: column 'event': unknown event 'smash'", r.stderr)

    def test_bad_summary(self):
        with open(self.json) as f:
            summary = json.load(f)
        del summary["misses"]["late"]
        r = self.bad_input(summary=summary)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("no field 'misses.late'", r.stderr)
        summary["misses"]["late"] = 1
        summary["aim_T"] = [0.6, 0.0]
        r = self.bad_input(summary=summary)
        self.assertEqual(r.returncode, 2, r.stderr)
        self.assertIn("'aim_T' is not [x, y, z]", r.stderr)

    def test_usage(self):
        r = self.run_tool(self.log, self.json)
        self.assertEqual(r.returncode, 2)
        self.assertIn("--plots DIR and/or --animate", r.stderr)
        r = self.run_tool(os.path.join(self.tmp, "absent.csv"), self.json, "--plots", self.tmp)
        self.assertEqual(r.returncode, 2)
        self.assertIn("cannot read log", r.stderr)


if __name__ == "__main__":
    ap = argparse.ArgumentParser(add_help=False)
    ap.add_argument("--tool")
    ap.add_argument("--out", help="keep the synthetic log and the pictures in this folder")
    known, rest = ap.parse_known_args()
    if known.tool:
        PlotPlay.tool = os.path.abspath(known.tool)
    if known.out:
        PlotPlay.out = os.path.abspath(known.out)
    unittest.main(argv=[sys.argv[0]] + rest, verbosity=2)
