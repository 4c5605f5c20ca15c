"""A design study in Python: the torque capability of the R2 index finger
over a grid of proximal and medial torques, one batch through the exact
tension distribution, and a matplotlib figure of the torque scale alpha
(alpha < 1: the limits [8.9, 178] N cannot give the torque in full).

    python3 examples/python/design_study.py [OUT.png]
"""
import sys

import numpy as np

import tendon

R2 = tendon.Finger.load("r2-index").R  # the built-in R2 index finger, (3, 4) [m]


def main():
    tda = tendon.TensionDistribution(tendon.Map(R2), 8.9, 178.0)
    grid = np.linspace(-1.5, 1.5, 241)  # [N*m]
    proximal, medial = np.meshgrid(grid, grid)
    tau = np.column_stack([np.zeros(proximal.size), proximal.ravel(), medial.ravel()])
    result = tda.solve(tau, threads=2)  # 58081 torques, in C++
    alpha = result.alpha.reshape(proximal.shape)
    full = float((alpha >= 1.0).mean())
    print("%d torques: %.1f%% given in full, alpha down to %.3f; every tension in [%.1f, %.1f] N"
          % (tau.shape[0], 100 * full, alpha.min(), result.f.min(), result.f.max()))
    if result.f.min() < 8.9 - 1e-9 or result.f.max() > 178.0 + 1e-9:
        return 1
    if len(sys.argv) > 1:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, ax = plt.subplots(figsize=(5.5, 4.5))
        c = ax.contourf(proximal, medial, alpha, levels=np.linspace(0, 1, 11))
        fig.colorbar(c, label="alpha (torque scale)")
        ax.set_xlabel("proximal torque [N*m]")
        ax.set_ylabel("medial torque [N*m]")
        ax.set_title("R2 index finger, f in [8.9, 178] N, yaw torque 0")
        fig.tight_layout()
        fig.savefig(sys.argv[1], dpi=110)
        print("wrote", sys.argv[1])
    return 0


if __name__ == "__main__":
    sys.exit(main())
