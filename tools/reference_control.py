#!/usr/bin/env python3
"""Independent LQR reference generator for the dicycle (Segway) simulator.

Builds the linear state-space model from the mass-matrix system (numpy.linalg.solve, no closed
forms), solves the continuous-time algebraic Riccati equation with scipy and writes

  tests/data/reference_lqr.json   A, b, P, K, closed-loop poles and the CARE residual per case

State y = [x, xdot, theta, thetadot], input u = F (the wheel force).
  A = M + Iw/R^2 + Mu,  B = Mu*L,  C = Iu + Mu*L^2
  linear model:  [[A, B], [B, C]] [xdd, thdd]^T = [F, B*g*(theta + beta)]^T
  As = [[0,1,0,0],[0,0,a23,0],[0,0,0,1],[0,0,a43,0]],  (a23, a43) = M^-1 [0, B*g]
  b  = [0, bx, 0, bt],                                  (bx, bt)   = M^-1 [1, 0]
beta only shifts the trim, so it does not enter As or b.

Per case (Q = diag(q), R = [[r]]):
  P = solve_continuous_are(As, b, Q, R), optionally refined by one Newton-Kleinman step (kept
  only if it lowers the residual); K = R^-1 b^T P; poles = eig(As - b K) sorted by (re, im);
  residual = ||As^T P + P As - P b R^-1 b^T P + Q||_F / ||Q||_F.
Each P is cross-checked against an independent solution from the ordered real Schur form of the
Hamiltonian matrix, and |K_x| against its exact value sqrt(q_x / r).  Plain float64 throughout (no mpmath).

The file also holds a `not_stabilizable` entry (com_distance = 0: the rider is not coupled to
the cart, so the theta modes cannot be reached); the script asserts that the PBH test fails.

Usage:  pip install scipy numpy && python3 tools/reference_control.py
"""
import argparse
import json
import os
import sys

import numpy as np
import scipy
import scipy.linalg as sla

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
DEFAULT_VEHICLE = dict(base_mass=35.0, user_mass=61.0, wheel_radius=0.127, wheel_inertia=2.0e-6,
                       user_inertia=20.0, com_distance=1.0, gravity=9.81)
Q_BASE = [1.0, 1.0, 10.0, 1.0]


def state_space(v):
    """(As, b) of the linear model, from the 2x2 mass-matrix system (solved numerically)."""
    a = v["base_mass"] + v["wheel_inertia"] / v["wheel_radius"] ** 2 + v["user_mass"]
    bb = v["user_mass"] * v["com_distance"]
    c = v["user_inertia"] + v["user_mass"] * v["com_distance"] ** 2
    mass = np.array([[a, bb], [bb, c]])
    a23, a43 = np.linalg.solve(mass, np.array([0.0, bb * v["gravity"]]))
    bx, bt = np.linalg.solve(mass, np.array([1.0, 0.0]))
    As = np.array([[0.0, 1.0, 0.0, 0.0],
                   [0.0, 0.0, a23, 0.0],
                   [0.0, 0.0, 0.0, 1.0],
                   [0.0, 0.0, a43, 0.0]])
    b = np.array([[0.0], [bx], [0.0], [bt]])
    return As, b


def care_residual(As, b, Q, R, P):
    res = As.T @ P + P @ As - P @ b @ np.linalg.solve(R, b.T @ P) + Q
    return float(np.linalg.norm(res, "fro") / np.linalg.norm(Q, "fro"))


def newton_kleinman(As, b, Q, R, P):
    """One Newton-Kleinman step: (As - bK)^T P1 + P1 (As - bK) + Q + K^T R K = 0."""
    K = np.linalg.solve(R, b.T @ P)
    acl = As - b @ K
    P1 = sla.solve_continuous_lyapunov(acl.T, -(Q + K.T @ R @ K))
    return 0.5 * (P1 + P1.T)


def hamiltonian_care(As, b, Q, R):
    """Stabilizing CARE solution from the ordered real Schur form of the Hamiltonian (check only)."""
    n = As.shape[0]
    H = np.block([[As, -b @ np.linalg.solve(R, b.T)], [-Q, -As.T]])
    _, U, sdim = sla.schur(H, output="real", sort="lhp")
    assert sdim == n, f"Hamiltonian has {sdim} stable eigenvalues, expected {n}"
    P = np.linalg.solve(U[:n, :n].T, U[n:, :n].T).T  # U21 U11^-1
    return 0.5 * (P + P.T)


def pbh_failures(M, N, tol=1e-10):
    """Eigenvalues lambda of M with Re >= 0 where rank [M - lambda I, N] < n (controllability PBH;
    for observability pass M^T, N^T)."""
    n = M.shape[0]
    bad = []
    for lam in np.linalg.eigvals(M):
        if lam.real < -tol:
            continue
        s = np.linalg.svd(np.hstack([M - lam * np.eye(n), N]), compute_uv=False)
        rank = int(np.sum(s > tol * max(1.0, s[0])))
        if rank < n:
            bad.append((complex(lam), rank))
    return bad


def sorted_pairs(z):
    return [[float(w.real), float(w.imag)] for w in sorted(z, key=lambda w: (w.real, w.imag))]


def lqr_case(name, vehicle, q, r):
    As, b = state_space(vehicle)
    Q, R = np.diag(q), np.array([[r]])
    assert not pbh_failures(As, b), f"{name}: (A, b) not stabilizable"
    assert not pbh_failures(As.T, np.diag(np.sqrt(q))), f"{name}: (A, Q^1/2) not detectable"

    P0 = sla.solve_continuous_are(As, b, Q, R)
    P0 = 0.5 * (P0 + P0.T)
    res0 = care_residual(As, b, Q, R, P0)
    P1 = newton_kleinman(As, b, Q, R, P0)
    res1 = care_residual(As, b, Q, R, P1)
    refined = res1 < res0
    P, res = (P1, res1) if refined else (P0, res0)

    K = np.linalg.solve(R, b.T @ P)  # 1x4
    poles = np.linalg.eigvals(As - b @ K)
    assert np.all(poles.real < 0), f"{name}: closed loop not stable: {poles}"
    assert np.all(np.linalg.eigvalsh(P) > 0), f"{name}: P not positive definite"
    # At s = 0 the return-difference identity gives |K_x| = sqrt(q_x / r) exactly (x enters
    # the open-loop characteristic polynomial only through the double pole at 0).
    kx = abs(float(K[0, 0])) / np.sqrt(q[0] / r)
    assert abs(kx - 1.0) < 1e-10, f"{name}: |K_x| / sqrt(q_x/r) = {kx!r}"
    Ph = hamiltonian_care(As, b, Q, R)
    dev = float(np.max(np.abs(Ph - P)) / np.max(np.abs(P)))
    assert dev < 1e-9, f"{name}: Hamiltonian-Schur P deviates by {dev:.2e}"
    dev_k = float(np.max(np.abs(np.linalg.solve(R, b.T @ Ph) - K)) / np.max(np.abs(K)))
    print(f"{name:32s} residual={res:.3e} (unrefined {res0:.3e}, refined={refined})"
          f"  schur-check P {dev:.1e} K {dev_k:.1e}", file=sys.stderr)
    return dict(name=name, vehicle=dict(vehicle), q=list(q), r=r,
                A=As.tolist(), b=b[:, 0].tolist(), P=P.tolist(), K=K[0].tolist(),
                poles=sorted_pairs(poles), residual=res, residual_unrefined=res0,
                newton_kleinman=bool(refined))


def not_stabilizable():
    v = dict(DEFAULT_VEHICLE, com_distance=0.0)
    As, b = state_space(v)
    bad = pbh_failures(As, b)
    assert bad, "com_distance = 0 should fail the PBH test"
    lam, rank = bad[0]
    assert abs(lam) == 0.0 and rank < 4, bad
    return dict(name="default-com_distance0", vehicle=v, A=As.tolist(), b=b[:, 0].tolist(),
                pbh_eigenvalue=[lam.real, lam.imag], pbh_rank=rank,
                reason="com_distance = 0 gives B = Mu*L = 0: theta is decoupled from x and F, "
                       "As has the eigenvalue 0 four times, and rank [As - 0*I, b] = 3 < 4, so the "
                       "theta modes (lambda = 0, Re >= 0) are uncontrollable; no stabilizing "
                       "LQR gain exists")


def build_cases():
    d = DEFAULT_VEHICLE
    heavy_user = dict(d, user_mass=120.0, user_inertia=20.0 * (120.0 / 61.0))
    heavy_wheel = dict(d, wheel_inertia=0.242, base_mass=35.0)
    return [
        ("default-r0.01", d, Q_BASE, 0.01),
        ("default-r1", d, Q_BASE, 1.0),
        ("default-q10_1_100_1-r0.001", d, [10.0, 1.0, 100.0, 1.0], 0.001),
        ("heavy_user-r0.01", heavy_user, Q_BASE, 0.01),
        # q_x = 0 would leave the x mode (double eigenvalue 0) unobservable in (A, Q^1/2): not
        # detectable, no stabilizing solution.  A small x weight is used instead.
        ("heavy_wheel-q0.1_1_10_1-r0.1", heavy_wheel, [0.1, 1.0, 10.0, 1.0], 0.1),
    ]


def write_json(path, obj):
    os.makedirs(os.path.dirname(path), exist_ok=True)
    with open(path, "w") as fh:  # json writes floats with repr(): shortest exact round-trip
        json.dump(obj, fh, indent=1, sort_keys=True, allow_nan=False)
        fh.write("\n")


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=os.path.join(ROOT, "tests", "data", "reference_lqr.json"))
    args = ap.parse_args()

    # The q_x = 0 variant of the heavy-wheel case really is not detectable.
    As5, _ = state_space(build_cases()[4][1])
    assert pbh_failures(As5.T, np.diag(np.sqrt([0.0, 1.0, 10.0, 1.0])))

    cases = [lqr_case(*c) for c in build_cases()]
    write_json(args.out, dict(generator="tools/reference_control.py", scipy=scipy.__version__,
                              numpy=np.__version__, cases=cases, not_stabilizable=not_stabilizable()))


if __name__ == "__main__":
    main()
