"""A finger file's step, plotted: `tendon.step()` runs the step of section
8.1 on the simulated finger under either law and returns the run as numpy
arrays named as `tendon-sim step --csv` names its columns.

    python3 examples/python/finger_step.py [FINGER.json] [OUT.png] [joint|tendon]
"""
import os
import sys

import numpy as np

import tendon

HERE = os.path.dirname(os.path.abspath(__file__))


def main():
    path = sys.argv[1] if len(sys.argv) > 1 else os.path.join(HERE, "..", "..", "fingers", "examples", "two-joint.json")
    out_png = sys.argv[2] if len(sys.argv) > 2 else "finger_step.png"
    law = sys.argv[3] if len(sys.argv) > 3 else "joint"
    finger = tendon.Finger.load(path)
    run = tendon.step(finger=path, controller=law)
    t, q, qref, f = run["t"], run["q"], run["qref"], run["f"]
    first = run["report"]["segments"][0]
    for j, name in enumerate(finger.joints):
        r = first["joints"][j]
        print("%-9s settles in %.3f s (analytic %.3f s), overshoot %.2f deg" % (name, r["settling_time"],
                                                                             r["analytic_settling_time"],
                                                                             r["overshoot_deg"]))
    low, high = f.min(), f.max()
    inside = finger.f_min - 1e-9 <= low and high <= finger.f_max + 1e-9
    print("tensions measured in [%.2f, %.2f] N, limits [%.1f, %.1f] N: %s"
          % (low, high, finger.f_min, finger.f_max, "inside" if inside else "NOT inside"))

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 5.5))
    for j, name in enumerate(finger.joints):
        line, = ax[0].plot(t, np.degrees(q[:, j]), label=name)
        ax[0].plot(t, np.degrees(qref[:, j]), color=line.get_color(), ls=":", lw=0.8)
    ax[0].set_ylabel("joint angle [deg]")
    ax[0].legend()
    ax[0].set_title("%s, %s-space law: the step (dotted: reference)" % (finger.name, law))
    ax[1].plot(t, f)
    ax[1].legend(["f%d" % i for i in range(f.shape[1])], ncol=f.shape[1], fontsize=8)
    for limit in (finger.f_min, finger.f_max):
        if limit <= 1.2 * high:
            ax[1].axhline(limit, color="k", lw=0.8, ls="--")
    ax[1].set_ylabel("tension [N]")
    ax[1].set_xlabel("t [s]")
    ax[1].set_title("tensions measured in [%.2f, %.2f] N (dashed: the limits in view)" % (low, high))
    fig.tight_layout()
    fig.savefig(out_png, dpi=110)
    print("wrote " + out_png)
    return 0


if __name__ == "__main__":
    sys.exit(main())
