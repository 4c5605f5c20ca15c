# Plots of the tendon-sim experiments (matplotlib). tendon-sim passes this
# script to /usr/bin/python3 on stdin; it can also be run by hand:
#   /usr/bin/python3 scripts/plot.py compare out/step_joint.csv out/step_tendon.csv out [JOINT,NAMES FINGER]
#   /usr/bin/python3 scripts/plot.py torque-ramp out/torque_ramp.csv out 4.4 36 [JOINT FINGER NAME...]
#   /usr/bin/python3 scripts/plot.py campaign out/campaign/runs.csv out/campaign 8.9 TITLE
#   /usr/bin/python3 scripts/plot.py pil out/pil.csv out/pil_host.csv out/pil_ticks.csv out [JOINT,NAMES FINGER]
#   /usr/bin/python3 scripts/plot.py plants out/plant_native.csv out/plant_mujoco.csv out/plant_mujoco-serial.csv out [JOINT,NAMES FINGER]
#   /usr/bin/python3 scripts/plot.py workspace out/workspace/workspace.csv out/workspace JOINT,NAMES FINGER
#   /usr/bin/python3 scripts/plot.py identify out/identify_arms.csv out/identify_residuals.csv out JOINT,NAMES LOG
import csv
import math
import re
import sys

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt

JOINTS = ["yaw", "proximal", "medial"]  # the R2 index finger's, when no names are given


def read(path):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    return {k: [float(r[k]) for r in rows] for k in rows[0].keys()}


def deg(v):
    return [x * 180.0 / math.pi for x in v]


def compare(joint_csv, tendon_csv, outdir, names=None, finger="r2-index"):
    js, ts = read(joint_csv), read(tendon_csv)
    n = sum(1 for k in js if k.startswith("qref"))
    joints = names.split(",") if names else JOINTS[:n]
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), sharey=True)
    for ax, data, title in ((axes[0], ts, "tendon space (20)(21)"), (axes[1], js, "joint space (30)")):
        for j, name in enumerate(joints):
            line, = ax.plot(data["t"], deg(data["q%d" % j]), label=name)
            ax.plot(data["t"], deg(data["qref%d" % j]), "--", color=line.get_color(), linewidth=0.8)
        ax.set_title(title)
        ax.set_xlabel("time [s]")
        ax.grid(True, alpha=0.3)
    axes[0].set_ylabel("joint angle [deg]")
    axes[1].legend(loc="center right")
    target = ", ".join("%g" % round(deg([js["qref%d" % j][0]])[0], 2) for j in range(n))
    fig.suptitle("%s: step to q = (%s) deg and back (dashed: reference)" % (finger, target))
    fig.tight_layout()
    fig.savefig(outdir + "/step_compare.png", dpi=120)

    # One joint under both laws: the second (R2's proximal), or the only one.
    k = 1 if n > 1 else 0
    fig, ax = plt.subplots(figsize=(7, 4))
    ax.plot(ts["t"], deg(ts["q%d" % k]), label="tendon space")
    ax.plot(js["t"], deg(js["q%d" % k]), label="joint space")
    ax.plot(js["t"], deg(js["qref%d" % k]), "k--", linewidth=0.8, label="reference")
    ax.set_xlabel("time [s]")
    ax.set_ylabel("%s joint angle [deg]" % joints[k])
    ax.set_title("%s joint under both laws" % joints[k].capitalize())
    ax.grid(True, alpha=0.3)
    ax.legend()
    fig.tight_layout()
    fig.savefig(outdir + "/step_%s.png" % file_stem(joints[k]), dpi=120)


def file_stem(name):
    """A joint's name as a file name: lower case, runs of other characters as one '_'
    (tendon-sim names the figure the same way)."""
    return re.sub(r"[^a-z0-9]+", "_", name.lower()).strip("_") or "joint"


def torque_ramp(path, outdir, f_min, f_max, joint=1, finger="r2-index", joints=None):
    d = read(path)
    joints = joints or JOINTS
    ramped = joints[joint]
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 7), sharex=True)
    for i in range(len(joints) + 1):
        a1.plot(d["t"], d["f%d" % i], label="tendon %d" % i)
    a1.axhline(f_min, color="k", linestyle=":", label="f_min")
    a1.axhline(f_max, color="k", linestyle="--", label="f_max")
    a1.set_ylabel("tension [N]")
    low = min(min(d["f%d" % i]) for i in range(len(joints) + 1))
    high = max(max(d["f%d" % i]) for i in range(len(joints) + 1))
    # The title states the plant's true tensions where the CSV has them
    # (ftrue0..); the readings shown carry the load cells' noise.
    true = "ftrue0" in d
    if true:
        low = min(min(d["ftrue%d" % i]) for i in range(len(joints) + 1))
        high = max(max(d["ftrue%d" % i]) for i in range(len(joints) + 1))
    # What was measured against the limits, by how much outside where it is.
    outside = []
    if low < f_min - 1e-9:
        outside.append("%.2f N below f_min" % (f_min - low))
    if high > f_max + 1e-9:
        outside.append("%.2f N above f_max" % (high - f_max))
    a1.set_title("%s: %s torque ramp (tensions as measured)\n%s tensions %.2f .. %.2f N against [f_min, f_max] = "
                 "[%g, %g] N: %s" % (finger, ramped, "true" if true else "measured", low, high, f_min, f_max,
                                     ", ".join(outside) if outside else "inside"), fontsize=9)
    a1.grid(True, alpha=0.3)
    a1.legend(ncol=3, fontsize=8)
    ref = d["tauref%d" % joint]
    scaled = [a * r for a, r in zip(d["alpha"], ref)]
    for j, name in enumerate(joints):
        a2.plot(d["t"], d["tau%d" % j], label=name + " (from tensions, (4))")
    a2.plot(d["t"], ref, "k-", linewidth=0.8, label=ramped + " reference")
    a2.plot(d["t"], scaled, "k--", linewidth=0.8, label="scaled solution alpha * reference")
    a2.set_xlabel("time [s]")
    a2.set_ylabel("joint torque [N m]")
    a2.grid(True, alpha=0.3)
    a2.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(outdir + "/torque_ramp.png", dpi=120)


def ramp_friction(path, outdir, wrap, finger):
    d = read(path)
    n = len([k for k in d if k.startswith("fd")])
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4.2), sharey=True)
    for i in range(n):
        fd = d["fd%d" % i]
        a1.plot(fd, [f - x for x, f in zip(fd, d["f%d" % i])], ".", markersize=1.5, label="tendon %d" % i)
        a2.plot(fd, [f - x for x, f in zip(fd, d["ffinger%d" % i])], ".", markersize=1.5, label="tendon %d" % i)
    top = max(max(d["fd%d" % i]) for i in range(n))
    for ax, title in ((a1, "as the load cells read it (actuator side)"), (a2, "where it reaches the finger")):
        ax.plot([0, top], [0, top * (math.exp(-wrap) - 1)], "k:", linewidth=0.8, label="f_d (e^-mu theta - 1)")
        ax.plot([0, top], [0, top * (math.exp(wrap) - 1)], "k--", linewidth=0.8, label="f_d (e^mu theta - 1)")
        ax.axhline(0, color="k", linewidth=0.5)
        ax.set_xlabel("requested tension f_d [N]")
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
    a1.set_ylabel("tension - f_d [N]")
    a2.legend(fontsize=8, markerscale=6)
    fig.suptitle("%s: torque ramp (section 8.3) with sheath friction mu theta = %g: tension errors grow with tension"
                 % (finger, wrap))
    fig.tight_layout()
    fig.savefig(outdir + "/torque_ramp_friction.png", dpi=120)


def campaign(path, outdir, f_min, title):
    with open(path) as f:
        rows = list(csv.DictReader(f))
    d = {k: [float(r[k]) for r in rows] for k in ("lowest_tension", "final_deviation_deg")}
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    low = d["lowest_tension"]
    a1.hist(low, bins=60, color="tab:blue")
    if f_min > 0:
        a1.axvline(f_min, color="k", linestyle=":", label="f_min")
        a1.axvline(f_min / 2, color="tab:red", linestyle="--", label="slack (f_min / 2)")
        a1.legend(fontsize=8)
    a1.set_xlabel("lowest true tension of the run [N]")
    a1.set_ylabel("runs")
    a1.set_yscale("log")
    a1.grid(True, alpha=0.3)
    dev = [max(v, 1e-3) for v in d["final_deviation_deg"]]
    top = math.log10(max(dev) * 1.01)
    a2.hist(dev, bins=[10 ** (-3 + (top + 3) * k / 60) for k in range(61)], color="tab:green")
    a2.set_xscale("log")
    a2.set_xlabel("final deviation from the designed response (35) [deg]")
    a2.set_ylabel("runs")
    a2.set_yscale("log")
    a2.grid(True, alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    fig.savefig(outdir + "/campaign.png", dpi=120)


def pil(pil_csv, host_csv, ticks_csv, outdir, names=None, finger="r2-index"):
    p, h, t = read(pil_csv), read(host_csv), read(ticks_csv)
    n = sum(1 for k in p if k.startswith("qref"))
    joints = names.split(",") if names else JOINTS[:n]
    fig, (a1, a2, a3) = plt.subplots(1, 3, figsize=(15, 4))
    for j, name in enumerate(joints):
        line, = a1.plot(p["t"], deg(p["q%d" % j]), label=name + " (target)")
        a1.plot(h["t"], deg(h["q%d" % j]), ":", color="k", linewidth=1.0)
    a1.plot([], [], ":", color="k", label="host, float")
    a1.set_xlabel("time [s]")
    a1.set_ylabel("joint angle [deg]")
    a1.legend(fontsize=8)
    for i in range(n + 1):
        a2.plot(p["t"], p["f%d" % i], label="f%d" % i)
        a2.plot(h["t"], h["f%d" % i], ":", color="k", linewidth=1.0)
    a2.set_xlabel("time [s]")
    a2.set_ylabel("tendon tension [N]")
    a2.legend(fontsize=8)
    dq = [max(abs(p["q%d" % j][k] - h["q%d" % j][k]) for j in range(n)) * 180.0 / math.pi for k in range(len(p["t"]))]
    df = [max(abs(p["f%d" % i][k] - h["f%d" % i][k]) for i in range(n + 1)) for k in range(len(p["t"]))]
    a3.semilogy(p["t"], [max(v, 1e-9) for v in dq], label="angle [deg]")
    a3.semilogy(p["t"], [max(v, 1e-9) for v in df], label="tension [N]")
    a3.axhline(0.05, color="tab:blue", linestyle="--", linewidth=0.8, label="target: 0.05 deg")
    a3.axhline(0.1, color="tab:orange", linestyle="--", linewidth=0.8, label="target: 0.1 N")
    a3.set_xlabel("time [s]")
    a3.set_ylabel("|target - host|, largest over joints / tendons")
    a3.legend(fontsize=8)
    for a in (a1, a2, a3):
        a.grid(True, alpha=0.3)
    fig.suptitle("%s: the controller on the Cortex-M4F image (QEMU) against the same controller on the host" % finger)
    fig.tight_layout()
    fig.savefig(outdir + "/pil_trace.png", dpi=120)
    counts = [c for c in t["instructions"] if c > 0]
    fig, ax = plt.subplots(figsize=(7, 4))
    lo, hi = int(min(counts)), int(max(counts))
    ax.hist(counts, bins=range(lo - lo % 4, hi + 8, 4), color="tab:blue")
    ax.axvline(1200, color="tab:red", linestyle="--", label="budget (1200)")
    ax.set_xlabel("instructions of the controller tick (counted on the target, -icount)")
    ax.set_ylabel("ticks")
    ax.set_yscale("log")
    ax.legend(fontsize=8)
    ax.grid(True, alpha=0.3)
    ax.set_title("%s: %d ticks, max %d" % (finger, len(counts), hi))
    fig.tight_layout()
    fig.savefig(outdir + "/pil_instructions.png", dpi=120)


def plants(native_csv, twin_csv, serial_csv, outdir, names=None, finger="r2-index"):
    nat, twin, ser = read(native_csv), read(twin_csv), read(serial_csv)
    n = sum(1 for k in nat if k.startswith("qref"))
    m = sum(1 for k in nat if k.startswith("f"))
    joints = names.split(",") if names else JOINTS[:n]
    fig, axes = plt.subplots(1, 3, figsize=(15, 4))
    ax = axes[0]
    for j, name in enumerate(joints):
        line, = ax.plot(nat["t"], deg(nat["q%d" % j]), label=name + " native", linewidth=2.5, alpha=0.45)
        ax.plot(twin["t"], deg(twin["q%d" % j]), "--", color=line.get_color(), linewidth=1.0,
                label=name + " MuJoCo twin")
        ax.plot(ser["t"], deg(ser["q%d" % j]), ":", color="k", linewidth=1.0,
                label="MuJoCo serial chain" if j == 0 else None)
    ax.set_xlabel("time [s]")
    ax.set_ylabel("joint angle [deg]")
    ax.set_title("joint angles")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=7)
    for ax, other, title in ((axes[1], twin, "MuJoCo twin - native"), (axes[2], ser, "MuJoCo serial chain - native")):
        for j, name in enumerate(joints):
            ax.plot(nat["t"], [(a - b) * 180.0 / math.pi for a, b in zip(other["q%d" % j], nat["q%d" % j])],
                    label=name + " [deg]")
        ax2 = ax.twinx()
        df = [max(abs(other["f%d" % i][k] - nat["f%d" % i][k]) for i in range(m)) for k in range(len(nat["t"]))]
        ax2.plot(nat["t"], df, color="0.6", linewidth=0.8, label="largest |tension difference| [N]")
        ax2.set_ylabel("largest tension difference [N]")
        ax.set_xlabel("time [s]")
        ax.set_ylabel("joint angle difference [deg]")
        ax.set_title(title)
        ax.grid(True, alpha=0.3)
        h1, l1 = ax.get_legend_handles_labels()
        h2, l2 = ax2.get_legend_handles_labels()
        ax.legend(h1 + h2, l1 + l2, fontsize=7, loc="upper right")
    fig.suptitle("%s: the same step and controller on the native plant and on MuJoCo" % finger)
    fig.tight_layout()
    fig.savefig(outdir + "/plants.png", dpi=120)


def workspace(path, outdir, names, finger):
    """The largest torque of each joint in each direction over the workspace:
    a line for one joint, a heat map over the first two joints for more (the
    other joints at their grid point nearest zero); poses where the map or
    (15) is refused are left blank."""
    d = read(path)
    names = names.split(",")
    n = len(names)
    rows = len(d["q0_deg"])
    keep = list(range(rows))
    for j in range(2, n):  # the slice: the other joints nearest zero
        near = min(set(d["q%d_deg" % j]), key=abs)
        keep = [k for k in keep if d["q%d_deg" % j][k] == near]
    fig, axes = plt.subplots(2, n, figsize=(4.2 * n, 6.4), squeeze=False)
    for j in range(n):
        for row, (key, word) in enumerate((("max_pos", "flexing (+)"), ("max_neg", "extending (-)"))):
            ax = axes[row][j]
            v = [abs(d[key + str(j)][k]) if d["condition_15"][k] > 0 else float("nan") for k in keep]
            if n == 1:
                ax.plot([d["q0_deg"][k] for k in keep], v)
                ax.set_xlabel("%s [deg]" % names[0])
                ax.set_ylabel("largest torque [N*m]")
            else:
                xs = sorted(set(d["q0_deg"][k] for k in keep))
                ys = sorted(set(d["q1_deg"][k] for k in keep))
                grid = [[float("nan")] * len(xs) for _ in ys]
                for k, val in zip(keep, v):
                    grid[ys.index(d["q1_deg"][k])][xs.index(d["q0_deg"][k])] = val
                im = ax.imshow(grid, origin="lower", aspect="auto", extent=[xs[0], xs[-1], ys[0], ys[-1]])
                fig.colorbar(im, ax=ax, label="N*m")
                ax.set_xlabel("%s [deg]" % names[0])
                ax.set_ylabel("%s [deg]" % names[1])
            finite = [x for x in v if x == x]
            span = "%.3f .. %.3f N*m" % (min(finite), max(finite)) if finite else "none"
            ax.set_title("%s %s: %s" % (names[j], word, span), fontsize=9)
    refused = sum(1 for k in range(rows) if d["condition_15"][k] == 0)
    where = "" if n <= 2 else " (slice: the other joints nearest 0)"
    fig.suptitle("%s: the largest torque of each joint alone, f in its limits%s; %d of %d poses refused"
                 % (finger, where, refused, rows))
    fig.tight_layout()
    fig.savefig(outdir + "/workspace.png", dpi=110)


def identify(arms_csv, residuals_csv, outdir, names, source):
    """The fitted moment arms of each joint over the logged range, each
    tendon's with its 2-sigma band and the prior's dashed; and the residual
    of each tendon's kinematics over the log (gaps: left out as slack)."""
    d = read(arms_csv)
    names = names.split(",")
    n = len(names)
    m = n + 1
    fig, axes = plt.subplots(1, n, figsize=(4.6 * n, 3.8), squeeze=False)
    for j in range(n):
        ax = axes[0][j]
        rows = [k for k in range(len(d["joint"])) if int(d["joint"][k]) == j]
        q = [d["q_deg"][k] for k in rows]
        for i in range(m):
            fit = [1e3 * d["fit%d" % i][k] for k in rows]
            band = [2e3 * d["se%d" % i][k] for k in rows]
            line, = ax.plot(q, fit, label="tendon %d" % i)
            ax.fill_between(q, [a - b for a, b in zip(fit, band)], [a + b for a, b in zip(fit, band)],
                            color=line.get_color(), alpha=0.25)
            prior = [1e3 * d["prior%d" % i][k] for k in rows]
            if all(p == p for p in prior):
                ax.plot(q, prior, "--", color=line.get_color(), linewidth=0.8)
        ax.axhline(0.0, color="k", linewidth=0.5)
        ax.set_xlabel("%s [deg]" % names[j])
        ax.set_ylabel("moment arm about %s [mm]" % names[j])
        ax.legend(fontsize=7)
    fig.suptitle("fitted moment arms over the logged range (bands: 2 sigma; dashed: the prior), %s" % source,
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(outdir + "/identify_arms.png", dpi=110)
    r = read(residuals_csv)
    fig, ax = plt.subplots(figsize=(8, 3.6))
    for i in range(m):
        ax.plot(r["t"], [1e6 * v for v in r["r%d" % i]], linewidth=0.6, label="tendon %d" % i)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("residual of x [um]")
    ax.legend(fontsize=7)
    ax.set_title("the kinematics' residual per tendon (gaps: samples left out as slack)", fontsize=9)
    fig.tight_layout()
    fig.savefig(outdir + "/identify_residuals.png", dpi=110)


if __name__ == "__main__":
    if sys.argv[1] == "compare":
        compare(sys.argv[2], sys.argv[3], sys.argv[4], *sys.argv[5:7])
    elif sys.argv[1] == "torque-ramp":
        extra = sys.argv[6:]
        torque_ramp(sys.argv[2], sys.argv[3], float(sys.argv[4]), float(sys.argv[5]),
                    int(extra[0]) if extra else 1, extra[1] if len(extra) > 1 else "r2-index", extra[2:] or None)
    elif sys.argv[1] == "ramp-friction":
        ramp_friction(sys.argv[2], sys.argv[3], float(sys.argv[4]), sys.argv[5])
    elif sys.argv[1] == "campaign":
        campaign(sys.argv[2], sys.argv[3], float(sys.argv[4]), sys.argv[5])
    elif sys.argv[1] == "pil":
        pil(sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5], *sys.argv[6:8])
    elif sys.argv[1] == "plants":
        plants(sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5], *sys.argv[6:8])
    elif sys.argv[1] == "workspace":
        workspace(sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5])
    elif sys.argv[1] == "identify":
        identify(sys.argv[2], sys.argv[3], sys.argv[4], sys.argv[5], sys.argv[6])
    else:
        sys.exit("unknown plot " + sys.argv[1])
