"""The pitchfork when the stiff direction faces the flow

With psi0 = 90 the rod's stiff direction faces the flow. The straight-bending branch loses
stability at a pitchfork, and two mirror branches on which the rod twists and bends sideways
take over. The diagram follows all three, stable parts solid and unstable parts dashed.
"""
import matplotlib.pyplot as plt

import rodnlp

sc = rodnlp.Scene(cauchy=1.0, lam=0.21, eta=1.2, weight=3.716, psi0=90.0)
d = rodnlp.bifurcation_diagram(sc, 1.0, 120.0, stability=False)
print(d.special_table[["kind", "cauchy", "branch", "status"]].to_string(index=False))
d.plot(title=r"$\lambda$ = 0.21, $\eta$ = 1.2, $W$ = 3.716, $\psi_0$ = 90°")
plt.savefig("pitchfork.png", dpi=110)
