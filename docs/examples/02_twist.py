"""How the rod twists

Equilibria of R3 at 30 m/s for several fibre angles psi0: the twist rate tau along the rod,
and the centrelines in 3-D with marks of each section's e_x direction. At psi0 = 0 and 90 the
rod does not twist; in between it twists to bring its soft direction into the flow.
"""
import matplotlib.pyplot as plt

import rodnlp
import rodnlp.plot

r3 = rodnlp.specimen("R3")
eqs = [rodnlp.solve(r3.scene(U=30.0, psi0=a)) for a in (0.0, 30.0, 60.0, 85.0)]
fig = plt.figure(figsize=(11, 4.5))
ax = fig.add_subplot(1, 2, 1)
for eq in eqs:
    p = eq.profile(101)
    ax.plot(p.s, p.tau, label=rf"$\psi_0$ = {eq.scene.psi0:g}°")
    print(f"psi0 = {eq.scene.psi0:4g} deg: root twist {eq.root_twist:+.4f}, drag {r3.drag(eq.R, 30.0):.4f} N")
ax.set_xlabel("$s/L$")
ax.set_ylabel(r"twist rate $\tau L$")
ax.grid(alpha=0.3)
ax.legend()
rodnlp.plot.shape(eqs, ax=fig.add_subplot(1, 2, 2, projection="3d"), sections=8)
fig.tight_layout()
plt.savefig("twist.png", dpi=110)
