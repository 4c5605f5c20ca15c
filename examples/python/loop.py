"""The 1 kHz loop written in Python: the joint-space law (30) holds the
simulated R2 index finger (motors, elastic tendons, the finger) through the
step of section 8.1, one tick at a time: read the sensors, update the
controller, step the plant by one period.

    python3 examples/python/loop.py [FINGER.json] [OUT.png]

It prints the run's figures and checks them against `tendon.step()`, the
same run done in C++: the two agree to the last bit.
"""
import sys
import time

import numpy as np

import tendon
from tendon.sim import Plant


def main():
    finger = tendon.Finger.load(sys.argv[1] if len(sys.argv) > 1 and sys.argv[1] else "r2-index")
    out_png = sys.argv[2] if len(sys.argv) > 2 else None
    controller = tendon.Controller(finger, law="joint")  # the gains and limits the experiments run
    plant = Plant(finger)  # the finger's sensors: load-cell noise, encoder quantisation
    plant.preload(controller)  # at rest with the tensions the controller asks for at rest

    dt, duration = 1e-3, 8.0
    target = np.radians(finger.step_deg)
    ticks = int(round(duration / dt))
    t = np.arange(1, ticks + 1) * dt
    q = np.zeros((ticks, finger.n))
    f = np.zeros((ticks, finger.n + 1))
    start = time.perf_counter()
    for k in range(ticks):
        q_d = target if k * dt < duration / 2 else np.zeros(finger.n)  # the step, and back at half the run
        s = plant.sensors()
        out = controller.update(s.tension, s.actuator_velocity, s.joint_angle, q_d=q_d)
        if out.status not in (tendon.ControlStatus.ok, tendon.ControlStatus.scaled):
            print("tick %d: %s" % (k, out.status))
        plant.step(out.u, dt)
        state = plant.state()
        q[k], f[k] = state.q, state.tension
    wall = time.perf_counter() - start

    print("%s: %d ticks in %.2f s of Python (%.1f us a tick, %.0fx real time)"
          % (finger.name, ticks, wall, 1e6 * wall / ticks, duration / wall))
    for j, name in enumerate(finger.joints):
        print("  %-9s at %.2f deg after the step to %.2f deg" % (name, np.degrees(q[ticks // 2 - 1, j]),
                                                                 finger.step_deg[j]))
    print("  tensions measured in [%.2f, %.2f] N (limits [%.1f, %.1f] N)" % (f.min(), f.max(), finger.f_min,
                                                                             finger.f_max))
    run = tendon.step(finger=finger._path, controller="joint", duration=duration)
    differs = float(np.abs(run["q"] - q).max())
    print("  against tendon.step(): largest difference in q %.3g rad" % differs)

    if out_png:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(2, 1, sharex=True, figsize=(7, 5.5))
        for j, name in enumerate(finger.joints):
            ax[0].plot(t, np.degrees(q[:, j]), label=name)
        ax[0].set_ylabel("joint angle [deg]")
        ax[0].legend()
        ax[0].set_title("%s: the loop in Python, %.1f us a tick" % (finger.name, 1e6 * wall / ticks))
        ax[1].plot(t, f)
        ax[1].legend(["f%d" % i for i in range(f.shape[1])], ncol=f.shape[1], fontsize=8)
        ax[1].axhline(finger.f_min, color="k", lw=0.8, ls="--")
        ax[1].set_ylabel("tension [N]")
        ax[1].set_xlabel("t [s]")
        ax[1].set_title("tensions measured in [%.2f, %.2f] N; f_min = %.1f N (dashed)" % (f.min(), f.max(),
                                                                                          finger.f_min))
        fig.tight_layout()
        fig.savefig(out_png, dpi=110)
        print("wrote " + out_png)
    return 0 if differs == 0.0 else 1


if __name__ == "__main__":
    sys.exit(main())
