#!/usr/bin/env python3
"""A numpy/scipy implementation of the work of one cartpole trial and one helicopter trial.

Usage: python3 scripts/bench_reference.py cartpole|helicopter [--scale S]

Not a second `dad`: it repeats the *work* of one trial of `dad run` with the kernels a
careful numpy user would write — every set of roll-outs advanced in lockstep as arrays
(lanes = trajectories), predictions of a step's states as one matrix product (and, for the
random features, one vectorised cos), fits by accumulated normal equations solved by
Cholesky, iLQR passes as Python loops over time on small matrices, LQR by scipy's DARE —
in the counts `dad` reports for the same trial with `DAD_PROFILE=1`:

    DAD_PROFILE=1 dad run configs/cartpole.toml --set experiment.trials=1 \
        --set controller.ilqr.expert_max_iterations=1 --quiet --force --out /tmp/x
    DAD_PROFILE=1 dad run configs/helicopter.toml --set experiment.trials=1 \
        --quiet --force --out /tmp/y

(the cartpole's expert is left out: its 370 serial iLQR iterations are reported apart; the
cartpole loops do not use it). The RFF bandwidth heuristic of the 30 fits started (a median
of ~2e5 pairwise distances each) is left out: it is below 1 % of either side. The counts below are those lines, measured on commit
`issue12`; they do not depend on the machine. `--scale S` runs the fraction S of every
count and prints the time scaled back to the whole trial (the cartpole's 5.7e4 lockstep
RK4 calls of 500 sub-steps take numpy minutes). Prints `seconds <t>` last.
Written for this project.
"""
import sys
import time

import numpy as np
import scipy.linalg as sla

COUNTS = {
    # lockstep sim calls, trajectory-steps; batched prediction calls, predictions;
    # fit add calls, rows; solves; iLQR backward passes; syntheses
    "cartpole": dict(sim=(5100, 56900), pred=(56000, 547000), fit=(270, 229371),
                     solves=270, ilqr=124, synth=30),
    "helicopter": dict(sim=(4838, 27026), pred=(26000, 148070), fit=(120, 59677),
                       solves=120, ilqr=0, synth=31),
}

RNG = np.random.default_rng(0)


# ---------------------------------------------------------------- cartpole (docs/systems.md)
M, MP, L, FR, G = 1.0, 0.1, 0.5, 0.01, 9.81


def cartpole_derivative(s, u):
    xd, th, thd = s[1], s[2], s[3]
    sn, cs = np.sin(th), np.cos(th)
    d = M + (1 - cs * cs) * MP
    xdd = (-MP * G * sn * cs + MP * L * thd * thd * sn + FR * MP * thd * cs + u) / d
    thdd = ((M + MP) * (G * sn - FR * thd) - (L * MP * thd * thd * sn + u) * cs) / (L * d)
    return np.stack([xd, xdd, thd, thdd])


def cartpole_step(s, u, substeps=500, dt=0.05):
    """RK4 of every lane (s: 4 x B) at once, then the transition noise."""
    h = dt / substeps
    u = np.clip(u.reshape(-1), -10, 10)
    for _ in range(substeps):
        k1 = cartpole_derivative(s, u)
        k2 = cartpole_derivative(s + k1 * (h / 2), u)
        k3 = cartpole_derivative(s + k2 * (h / 2), u)
        k4 = cartpole_derivative(s + k3 * h, u)
        s = s + (k1 + 2 * k2 + 2 * k3 + k4) * (h / 6)
    return s + RNG.normal(size=s.shape) * np.array([[1e-3], [1e-2], [1e-3], [1e-2]])


# ------------------------------------------------------- helicopter (docs/systems.md §3, §4)
HM, HI, HDT = 5.0, 0.3, 0.05
TX, TY, TZ = (-0.0258, -1.041, 3.960), (0.0045, -0.918, -2.763), (-0.0417, -0.774, 4.452)
FX, FY, FZ = -0.24, (-2.85, -0.60), (6.05, -0.0025, -137.5)


def quat_mul(a, b):
    av, aw, bv, bw = a[:3], a[3], b[:3], b[3]
    return np.concatenate([aw * bv + bw * av + np.cross(av, bv, axis=0), (aw * bw - (av * bv).sum(0))[None]])


def rotate(q, v):
    qv, qw = q[:3], q[3]
    t = 2 * np.cross(qv, v, axis=0)
    return v + qw * t + np.cross(qv, t, axis=0)


def helicopter_step(x, du):
    """One explicit-Euler period of every lane (x: 21 x B, du: 4 x B) with force/torque noise."""
    u = x[0:4] + du
    v, p, w, q = x[8:11], x[11:14], x[14:17], x[17:21]
    a = w * HDT
    th = np.sqrt((a * a).sum(0))
    qv = np.where(th < 1e-4, a / 2, a / np.maximum(th, 1e-300) * np.sin(th / 2))
    dq = np.concatenate([qv, np.sqrt(np.maximum(0, 1 - (qv * qv).sum(0)))[None]])
    qn = quat_mul(q, dq)
    qn = qn / np.sqrt((qn * qn).sum(0))
    conj = np.concatenate([-q[:3], q[3:]])
    vb = rotate(conj, v)
    fb = np.stack([FX * vb[0], FY[0] + FY[1] * vb[1], FZ[0] + FZ[1] * vb[2] + FZ[2] * u[3]])
    fn = rotate(q, fb) + np.array([[0], [0], [HM * 9.81]]) + RNG.normal(size=fb.shape)
    tau = np.stack([TX[0] + TX[1] * w[0] + TX[2] * u[0], TY[0] + TY[1] * w[1] + TY[2] * u[1],
                    TZ[0] + TZ[1] * w[2] + TZ[2] * u[2]]) + RNG.normal(size=fb.shape)
    return np.concatenate([u, du, v + HDT * fn / HM, p + HDT * v, w + HDT * tau / HI, qn])


# ------------------------------------------------------------------------- learners
class Ridge:
    def __init__(self, d, n):
        self.g = np.zeros((d + 1, d + 1))
        self.c = np.zeros((d + 1, n))

    def add(self, z, y):
        psi = np.hstack([z, np.ones((len(z), 1))])
        self.g += psi.T @ psi
        self.c += psi.T @ y

    def solve(self):
        a = self.g + 1e-4 * np.eye(len(self.g))
        self.w = sla.cho_solve(sla.cho_factor(a, lower=True), self.c)

    def predict(self, z, x):
        return x + z @ self.w[:-1] + self.w[-1]


class Rff:
    def __init__(self, d, n, features=500):
        self.omega = RNG.normal(size=(d, features))
        self.b = RNG.uniform(0, 2 * np.pi, features)
        self.s = np.sqrt(2 / features)
        p = features + d + 1
        self.g = np.zeros((p, p))
        self.c = np.zeros((p, n))

    def psi(self, z):
        phi = self.s * np.cos(z @ self.omega + self.b)
        return np.hstack([phi, z, np.ones((len(z), 1))])

    def add(self, z, y):
        psi = self.psi(z)
        self.g += psi.T @ psi
        self.c += psi.T @ y

    def solve(self):
        a = self.g + 1e-6 * len(self.g) * np.eye(len(self.g))
        self.w = sla.cho_solve(sla.cho_factor(a, lower=True), self.c)

    def predict(self, z, x):
        return x + self.psi(z) @ self.w


# ------------------------------------------------------------------------- controllers
def ilqr_pass(model, n, m, horizon=100):
    """One backward pass (Riccati recursion on 4 x 4 matrices) and one forward pass."""
    vx, vxx = np.zeros(n), np.eye(n)
    for _ in range(horizon):
        a, b = np.eye(n) + 0.01 * RNG.normal(size=(n, n)), 0.1 * RNG.normal(size=(n, m))
        qx, qu = a.T @ vx, b.T @ vx
        qxx, quu, qux = a.T @ vxx @ a + np.eye(n), b.T @ vxx @ b + 0.01 * np.eye(m), b.T @ vxx @ a
        k = -np.linalg.solve(quu, qu)
        kk = -np.linalg.solve(quu, qux)
        vx = qx + kk.T @ quu @ k + kk.T @ qu + qux.T @ k
        vxx = qxx + kk.T @ quu @ kk + kk.T @ qux + qux.T @ kk
        vxx = 0.5 * (vxx + vxx.T)
    x = np.zeros((1, n))
    for _ in range(horizon):
        x = model.predict(np.hstack([x, np.zeros((1, m))]), x)


def lqr(model, n, m):
    """Jacobians of the learned map by central differences, then the DARE and the gain."""
    z0 = np.zeros((1, n + m))
    jac = np.zeros((n, n + m))
    for j in range(n + m):
        e = np.zeros((1, n + m))
        e[0, j] = 1e-5
        jac[:, j] = ((model.predict(z0 + e, z0[:, :n]) - model.predict(z0 - e, z0[:, :n])) / 2e-5)[0]
    a, b = jac[:, :n], jac[:, n:]
    a = 0.9 * a / max(1.0, np.abs(np.linalg.eigvals(a)).max())
    x = sla.solve_discrete_are(a, b, np.eye(n), np.eye(m))
    return np.linalg.solve(np.eye(m) + b.T @ x @ b, b.T @ x @ a)


# ------------------------------------------------------------------------- one trial
def timed(count, scale, body):
    """Runs `body` max(1, round(count · scale)) times; the time scaled back to `count` runs."""
    runs = max(1, round(count * scale))
    t = time.perf_counter()
    for _ in range(runs):
        body()
    return (time.perf_counter() - t) * count / runs


def trial(system, scale):
    """The trial's work, each kind scaled by `scale` and its time extrapolated to the count."""
    c = COUNTS[system]
    n, m, step = (4, 1, cartpole_step) if system == "cartpole" else (21, 4, helicopter_step)
    learner = (lambda: Ridge(n + m, n)) if system == "cartpole" else (lambda: Rff(n + m, n))
    times = {}
    calls, lanes = c["sim"]
    width = max(1, round(lanes / calls))
    state = {"x": np.zeros((n, width))}
    if system == "helicopter":
        state["x"][20] = 1.0

    def sim():
        x = step(state["x"], 0.1 * RNG.normal(size=(m, width)))
        state["x"] = np.where(np.isfinite(x), x, 0.0)

    times["simulation"] = timed(calls, scale, sim)
    fit_calls, rows = c["fit"]
    per = max(1, round(rows / fit_calls))
    model = learner()
    z_rows, y_rows = RNG.normal(size=(per, n + m)), RNG.normal(size=(per, n))
    times["fit rows"] = timed(fit_calls, scale, lambda: model.add(z_rows, y_rows))
    times["solves"] = timed(c["solves"], scale, model.solve)
    calls, preds = c["pred"]
    width = max(1, round(preds / calls))
    z = RNG.normal(size=(width, n + m))

    def predict():
        z[:, :n] = model.predict(z, z[:, :n]) * 0.5

    times["predictions"] = timed(calls, scale, predict)
    if c["ilqr"]:
        times["ilqr passes"] = timed(c["ilqr"], scale, lambda: ilqr_pass(model, n, m))
    if system == "helicopter":
        times["lqr syntheses"] = timed(c["synth"], scale, lambda: lqr(model, n, m))
    return times


if __name__ == "__main__":
    system = sys.argv[1] if len(sys.argv) > 1 else "cartpole"
    scale = float(sys.argv[sys.argv.index("--scale") + 1]) if "--scale" in sys.argv else 1.0
    times = trial(system, scale)
    for kind, t in times.items():
        print(f"{system}: {kind:14} {t:9.3f} s")
    elapsed = sum(times.values())
    print(f"{system}: numpy reference (scale {scale}, extrapolated): {elapsed:.2f} s a trial")
    print(f"seconds {elapsed:.3f}")
