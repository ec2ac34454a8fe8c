"""Vibration modes of an equilibrium

The lowest modes of R3 at 35 m/s with psi0 = 90 (on a side branch past the pitchfork), with
R3's own rotary inertia and fluid damping. Marks along the section's e_x direction show the
twist of each mode; the table gives the frequencies and energy shares.
"""
import matplotlib.pyplot as plt

import rodnlp

r3 = rodnlp.specimen("R3")
eq = rodnlp.solve(r3.scene(U=35.0, psi0=90.0))
m = rodnlp.modes(eq, n=6)
print(m.stability.verdict)
print(m.table[["mode", "frequency_hz", "growth", "kind", "share_bx", "share_by", "share_t"]].to_string(index=False))
m.plot()
plt.savefig("modes.png", dpi=90)
