#!/usr/bin/env python3
"""High-precision cartpole trajectories from the equations of docs/systems.md.

Usage: python3 scripts/cartpole_reference.py > tests/fixtures/cartpole_reference.csv

Pure standard library: `decimal` at 50 significant digits, sin and cos by their Taylor
series after reduction by a 60-digit pi. The scheme is the authors' simulator's (classic
RK4, ceil(dt / 1e-4) = 500 fixed sub-steps per 0.05 s control period, the force clipped to
+-10 N), so the rows are that simulator's trajectories without floating-point round-off;
`tests/cartpole_reference.rs` checks dad's noise-free steps against them to 1e-9.
Written for this project.

Columns: case, step t, x_t, xdot_t, theta_t, thetadot_t (t = 0 is the initial state; the
force of step t is in `FORCES` below, repeated in the test).
"""
from decimal import Decimal, getcontext

getcontext().prec = 50
PI = Decimal("3.14159265358979323846264338327950288419716939937510582097494459")

M, MP, L, F, G = (Decimal(v) for v in ("1.0", "0.1", "0.5", "0.01", "9.81"))
DT, SUBSTEPS, LIMIT = Decimal("0.05"), 500, Decimal(10)
STEPS = 20


def sin_cos(x):
    """(sin x, cos x) by Taylor series after reducing x into [-pi, pi]."""
    two_pi = 2 * PI
    k = (x / two_pi).to_integral_value()
    r = x - k * two_pi
    s, c = Decimal(0), Decimal(0)
    # Term k is r^k / k!: it adds to cos (k even) or sin (k odd), signs + + - - by k mod 4.
    power = Decimal(1)
    fact = Decimal(1)
    k2 = 0
    while True:
        t = power / fact
        if k2 % 4 == 0:
            c += t
        elif k2 % 4 == 1:
            s += t
        elif k2 % 4 == 2:
            c -= t
        else:
            s -= t
        if k2 > 10 and abs(t) < Decimal("1e-60"):
            break
        k2 += 1
        power *= r
        fact *= k2
    return s, c


def derivative(s, u):
    xd, th, thd = s[1], s[2], s[3]
    sn, cs = sin_cos(th)
    d = M + (1 - cs * cs) * MP
    xdd = (-MP * G * sn * cs + MP * L * thd * thd * sn + F * MP * thd * cs + u) / d
    thdd = ((M + MP) * (G * sn - F * thd) - (L * MP * thd * thd * sn + u) * cs) / (L * d)
    return [xd, xdd, thd, thdd]


def step(s, u):
    u = max(-LIMIT, min(LIMIT, u))
    h = DT / SUBSTEPS
    for _ in range(SUBSTEPS):
        k1 = derivative(s, u)
        k2 = derivative([a + b * h / 2 for a, b in zip(s, k1)], u)
        k3 = derivative([a + b * h / 2 for a, b in zip(s, k2)], u)
        k4 = derivative([a + b * h for a, b in zip(s, k3)], u)
        s = [a + (p + 2 * q + 2 * r + w) * h / 6 for a, p, q, r, w in zip(s, k1, k2, k3, k4)]
    return s


# (initial state, forces of the 20 steps); the force sequences are exact decimals.
CASES = [
    (["0", "0", "3.14159265358979", "0"], ["0"] * STEPS),
    (["0.1", "-0.2", "2.5", "0.5"], [str((-1) ** t * 3) for t in range(STEPS)]),
    (["-0.3", "1.0", "0.2", "-1.5"], [str(t - 8) for t in range(STEPS)]),
    (["0", "0.5", "-1.0", "4.0"], ["12.5", "-7.25"] * (STEPS // 2)),
]

if __name__ == "__main__":
    print("case,step,x,xdot,theta,thetadot")
    for c, (s0, forces) in enumerate(CASES):
        s = [Decimal(v) for v in s0]
        print(f"{c},0," + ",".join(f"{float(v)!r}" for v in s))
        for t, u in enumerate(forces):
            s = step(s, Decimal(u))
            print(f"{c},{t + 1}," + ",".join(f"{float(v)!r}" for v in s))
