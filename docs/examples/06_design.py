"""Where should the fibres go?

Choose the stiffness ratios lambda and eta of a rod with R3's weight at psi0 = 45 to minimise
its mean drag at two flow loads, keeping the tip at least half a length up.
"""
import matplotlib.pyplot as plt
import numpy as np

import rodnlp
import rodnlp.plot

res = rodnlp.design(rodnlp.Scene(cauchy=100.0, weight=3.716, psi0=45.0),
                    vary={"lam": (0.05, 1.0), "eta": (0.2, 20.0)},
                    operating_points=[{"cauchy": 30.0}, {"cauchy": 100.0}],
                    objective="mean R", constraints=["z_tip >= 0.5"])
print(res.summary())
best = res.equilibria[0].scene
ref = rodnlp.Scene(cauchy=0.1, lam=0.21, eta=1.2, weight=3.716, psi0=45.0)
c = np.geomspace(1, 200, 30)
fig, ax = plt.subplots(figsize=(6, 4.2))
for sc, name in ((ref, r"R3's $\lambda$, $\eta$"), (best.replace(cauchy=0.1), "the design")):
    df = rodnlp.sweep(sc, cauchy=c, stability=False)
    ax.loglog(df.cauchy, df.R, label=name)
for op in (30.0, 100.0):
    ax.axvline(op, color="0.6", ls=":", lw=1)
ax.set_xlabel("$C_Y$")
ax.set_ylabel("\u211b")
ax.grid(True, which="both", alpha=0.3)
ax.legend()
fig.tight_layout()
plt.savefig("design.png", dpi=110)
