"""What the drag depends on

Exact derivatives of every output of R3 at 20 m/s, psi0 = 45, with respect to its physical
inputs. The tornado chart ranks the inputs by elasticity (a 1 % change of the input changes
the drag by about that many per cent); d, rho and C_D act only through the Cauchy number, so
they are one bar.
"""
import matplotlib.pyplot as plt

import rodnlp

r3 = rodnlp.specimen("R3")
s = rodnlp.sensitivities(rodnlp.solve(r3.scene(U=20.0, psi0=45.0)), r3)
print(s.report())
s.plot("drag_N")
plt.savefig("tornado.png", dpi=110)
