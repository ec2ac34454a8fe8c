"""A forward sweep of the specimen R3

The article's specimen R3 with its fibres at psi0 = 45 degrees to the flow, from 5 to 65 m/s:
the drag grows much slower than U^2 (the rod bends and twists out of the flow), and the tip
moves sideways (Y) because the rod twists to bend on its soft direction.
"""
import matplotlib.pyplot as plt
import numpy as np

import rodnlp
import rodnlp.plot

r3 = rodnlp.specimen("R3")
df = rodnlp.sweep(r3, speed=np.linspace(5, 65, 25), psi0=45.0)
print(df[["U", "drag_N", "x_tip_mm", "y_tip_mm", "z_tip_mm", "stable"]].iloc[::4].to_string(index=False))
rodnlp.plot.sweep(df, title=r"R3, $\psi_0$ = 45°")
plt.savefig("sweep.png", dpi=110)
