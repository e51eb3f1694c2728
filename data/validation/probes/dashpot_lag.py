"""The dashpots' half-step velocity at 1, 4 and 8 Δt_ref: one head-on collision of two small
grains (the paper's polyurethane, e = 0.3), integrated with the kernel's normal law (Hertz
spring, LIGGGHTS damping γ_n = −2√(5/6) β √(S_n m*)) as the engine steps it (velocity Verlet:
the force at x^{n+1} sees v^{n+½}), and with the dashpot on the predicted full-step velocity
v^{n+½} − ½Δt F^n/m* (the "synchronized" form data/validation/README.md proposed testing).
Prints the restitution coefficient, the contact time and the peak overlap against a run at
Δt_ref/10. Plain Python, no inputs; the reference for "What the 8 Δt_ref drag bias may be".

usage: python3 dashpot_lag.py
"""

import math

E, NU, RHO = 4.14e6, 0.5, 1280.0  # data/scenes/paper.toml, grain material
D, H = 0.004, 0.0032  # small grain diameter, thickness
DT_REF = 3.2e-6
M = RHO * math.pi * (D / 2) ** 2 * H
Y_EFF = 1 / (2 * (1 - NU * NU) / E)
R_EFF, M_EFF = D / 4, M / 2
E_REST = 0.3
BETA = math.log(E_REST) / math.sqrt(math.log(E_REST) ** 2 + math.pi**2)
PREF = -2 * math.sqrt(5 / 6) * BETA


def force(delta, rate):
    """Normal force at overlap `delta` closing at `rate` = dδ/dt (docs: PHYSICS.md §3.2)."""
    root = math.sqrt(R_EFF * delta)
    k_n = 4 / 3 * Y_EFF * root
    gamma = PREF * math.sqrt(2 * Y_EFF * root * M_EFF)
    return k_n * delta + gamma * rate


def collide(dt, v0, synchronized):
    """(restitution, contact time, peak overlap) of a collision at approach speed v0."""
    delta, rate, f, steps, peak = 0.0, v0, 0.0, 0, 0.0
    while True:
        half = rate - 0.5 * dt * f / M_EFF
        delta += dt * half
        steps += 1
        if delta <= 0.0:
            return -half / v0, steps * dt, peak
        seen = half - 0.5 * dt * f / M_EFF if synchronized else half
        f = force(delta, seen)
        peak = max(peak, delta)
        rate = half - 0.5 * dt * f / M_EFF


for v0 in (0.003, 0.03):
    e0, t0, p0 = collide(DT_REF / 10, v0, False)
    print(f"v0 = {v0} m/s: at dt_ref/10 e = {e0:.4f}, contact {1e6 * t0:.0f} us, peak overlap {1e6 * p0:.3f} um")
    for k in (1, 4, 8):
        for sync in (False, True):
            e, t, p = collide(k * DT_REF, v0, sync)
            print(f"  {k} dt_ref, dashpot on {'predicted full-step' if sync else 'half-step'} velocity: "
                  f"e = {e:.4f} ({100 * (e / e0 - 1):+.2f} %), contact time {100 * (t / t0 - 1):+.2f} %, "
                  f"peak overlap {100 * (p / p0 - 1):+.2f} %")
