"""Symbolic derivation of the exact ABP results in ``particles/brownian/exact.py`` (sympy, ~20 s).

Model: overdamped active Brownian particle in d dimensions, ``dr = (v0 p - kappa r) dt + sqrt(2 D_t) dW``,
``p`` a Brownian motion on the unit sphere S^(d-1) with rotational diffusivity ``D_r``. Its generator is

    L f = (v0 p - kappa r).grad_r f + D_t lap_r f + D_r lap_S f        (lap_S: Laplace-Beltrami on S^(d-1)).

What the script does (each step asserts its result, so it fails loudly if an identity is wrong):

1. Ito rules on the sphere, checked in explicit angles for d = 2 (p = (cos t, sin t)) and d = 3
   (polar angles): lap_S p_a = -(d-1) p_a, lap_S (p_a p_b) = -2d (p_a p_b - delta_ab/d).
2. The generator restricted to functions f(R, s) of R = |r|^2 and s = r.p, for general d:
       L f = (2 v0 s - 2 kappa R + 2 d D_t) f_R + (v0 - (kappa + (d-1) D_r) s) f_s
             + D_t (4 R f_RR + 4 s f_Rs + f_ss) + D_r (R - s^2) f_ss,
   checked against the explicit d = 2 and d = 3 generators on R, s, s^2, R s, R^2.
3. The closed hierarchy for <s>, <R>, <s^2>, <R s>, <R^2>, solved at stationarity (general d); prints the
   closed forms and the excess kurtosis of one Cartesian component.
4. An independent route to <x^2>, <x^4> that does NOT assume isotropy: the closed hierarchy of the
   mixed moments <x^n u^m>, u = p_x, n + m <= 4, from L g(x, u) = (v0 u - kappa x) g_x + D_t g_xx
   + D_r [(1 - u^2) g_uu - (d-1) u g_u] (also checked in explicit angles). It reproduces
   <x^2> = <R>/d and <x^4> = 3 <R^2>/(d (d+2)) for symbolic d.
5. Sedimentation tail (stationary FP with drift v0 p - v_s z_hat, tail c = exp(-q z) f(p), p_z = cos t):
   the angular problem, its mapping onto Mathieu's equation in 2D, the zero-flux polar order, and the
   small-beta series of the ground eigenvalue eps_0(beta) of -lap_S - beta cos t in d = 2, 3.

Run: ``python docs/derivations/abp_trap_moments.py`` (needs sympy).
"""

from __future__ import annotations

import sympy as sp

d, Dt, Dr, v0, k = sp.symbols("d D_t D_r v_0 kappa", positive=True)
R, s = sp.symbols("R s", real=True)


def header(text):
    print("\n" + "=" * 78 + "\n" + text + "\n" + "=" * 78)


def is_zero(expr):
    return sp.simplify(sp.expand_trig(sp.expand(expr))) == 0


# --------------------------------------------------------------------------------------------------
# explicit generators in angles (d = 2, 3)
# --------------------------------------------------------------------------------------------------
t2 = sp.symbols("theta", real=True)
th, ph = sp.symbols("vartheta phi", real=True)
xs2 = sp.symbols("x y", real=True)
xs3 = sp.symbols("x y z", real=True)
P2 = [sp.cos(t2), sp.sin(t2)]
P3 = [sp.sin(th) * sp.cos(ph), sp.sin(th) * sp.sin(ph), sp.cos(th)]


def lapS2(f):
    return sp.diff(f, t2, 2)


def lapS3(f):
    return sp.diff(sp.sin(th) * sp.diff(f, th), th) / sp.sin(th) + sp.diff(f, ph, 2) / sp.sin(th) ** 2


def generator(f, xs, P, lapS):
    drift = sum((v0 * P[i] - k * xs[i]) * sp.diff(f, xs[i]) for i in range(len(xs)))
    return drift + Dt * sum(sp.diff(f, xi, 2) for xi in xs) + Dr * lapS(f)


explicit = {2: (xs2, P2, lapS2), 3: (xs3, P3, lapS3)}

header("1. Ito rules on the sphere")
for dim, (xs, P, lapS) in explicit.items():
    for a in range(dim):
        assert is_zero(lapS(P[a]) + (dim - 1) * P[a])
        for b in range(dim):
            rhs = -2 * dim * (P[a] * P[b] - sp.KroneckerDelta(a, b) / sp.Integer(dim))
            assert is_zero(lapS(P[a] * P[b]) - rhs)
    print(f"d={dim}: lap_S p = -(d-1) p,  lap_S pp = -2d (pp - I/d)   [verified]")

# --------------------------------------------------------------------------------------------------
# 2. generator on f(R, s), general d
# --------------------------------------------------------------------------------------------------
def L_Rs(f):
    fR, fs = sp.diff(f, R), sp.diff(f, s)
    return sp.expand((2 * v0 * s - 2 * k * R + 2 * d * Dt) * fR + (v0 - (k + (d - 1) * Dr) * s) * fs
                     + Dt * (4 * R * sp.diff(f, R, 2) + 4 * s * sp.diff(f, R, s) + sp.diff(f, s, 2))
                     + Dr * (R - s**2) * sp.diff(f, s, 2))


header("2. generator on functions of R = r.r, s = r.p (general d), checked in d = 2, 3")
basis = [s, R, s**2, R * s, R**2]
for dim, (xs, P, lapS) in explicit.items():
    Rx = sum(xi**2 for xi in xs)
    sx = sum(xi * pi for xi, pi in zip(xs, P))
    for f in basis:
        lhs = generator(f.subs({R: Rx, s: sx}, simultaneous=True), xs, P, lapS)
        rhs = L_Rs(f).subs(d, dim).subs({R: Rx, s: sx}, simultaneous=True)
        assert is_zero(lhs - rhs), (dim, f)
    print(f"d={dim}: verified on {basis}")
for f in basis:
    print(f"  L[{f}] = {sp.collect(L_Rs(f), [R**2, R * s, s**2, R, s])}")

# --------------------------------------------------------------------------------------------------
# 3. stationary hierarchy
# --------------------------------------------------------------------------------------------------
header("3. stationary moments (general d)")
m_s, m_R, m_s2, m_Rs, m_R2 = unknowns = sp.symbols("m_s m_R m_s2 m_Rs m_R2")
mono = {s: m_s, R: m_R, s**2: m_s2, R * s: m_Rs, R**2: m_R2}


def expectation(poly):
    poly = sp.Poly(sp.expand(poly), R, s)
    out = 0
    for (i, j), c in poly.terms():
        term = R**i * s**j
        out += c * (1 if term == 1 else mono[term])
    return out


eqs = [expectation(L_Rs(f)) for f in basis]
sol = sp.solve(eqs, unknowns, dict=True)[0]
gamma = k + (d - 1) * Dr
closed = {
    m_s: v0 / gamma,
    m_R: d * Dt / k + v0**2 / (k * gamma),
    m_s2: (Dt + Dr * (d * Dt / k + v0**2 / (k * gamma)) + v0**2 / gamma) / (k + d * Dr),
}
closed[m_Rs] = (v0 * closed[m_R] + 2 * v0 * closed[m_s2] + 2 * (d + 2) * Dt * closed[m_s]) / (3 * k + (d - 1) * Dr)
closed[m_R2] = ((d + 2) * Dt * closed[m_R] + v0 * closed[m_Rs]) / k
for u in unknowns:
    assert sp.simplify(sol[u] - closed[u]) == 0
names = {m_s: "<r.p>", m_R: "<r^2>", m_s2: "<(r.p)^2>", m_Rs: "<r^2 (r.p)>", m_R2: "<r^4>"}
for u in unknowns:
    print(f"{names[u]:12s} = {sp.factor(sol[u])}")
x2 = sol[m_R] / d
x4 = 3 * sol[m_R2] / (d * (d + 2))
excess = sp.factor(sp.simplify(x4 / x2**2 - 3))
excess_closed = (-6 * k * v0**4 * (3 * k + (4 * d - 1) * Dr)
                 / ((d + 2) * (k + d * Dr) * (3 * k + (d - 1) * Dr) * (d * Dt * gamma + v0**2) ** 2))
assert sp.simplify(excess - excess_closed) == 0
print(f"excess kurtosis <x^4>/<x^2>^2 - 3 = {excess_closed}")
print(f"  d=2, D_t=0: {sp.factor(excess_closed.subs({d: 2, Dt: 0}))}")

# --------------------------------------------------------------------------------------------------
# 4. independent: mixed moments <x^n u^m>, u = p_x, no isotropy assumed
# --------------------------------------------------------------------------------------------------
header("4. <x^n p_x^m> hierarchy (no isotropy assumption)")
x, u = sp.symbols("x u", real=True)


def L_xu(g):
    return sp.expand((v0 * u - k * x) * sp.diff(g, x) + Dt * sp.diff(g, x, 2)
                     + Dr * ((1 - u**2) * sp.diff(g, u, 2) - (d - 1) * u * sp.diff(g, u)))


for dim, (xs, P, lapS) in explicit.items():
    for n in range(4):
        for m in range(4):
            g = x**n * u**m
            lhs = generator(g.subs({x: xs[0], u: P[0]}, simultaneous=True), xs, P, lapS)
            rhs = L_xu(g).subs(d, dim).subs({x: xs[0], u: P[0]}, simultaneous=True)
            assert is_zero(lhs - rhs), (dim, n, m)
    print(f"d={dim}: L on x^n p_x^m verified (n, m < 4)")
pairs = [(n, m) for n in range(5) for m in range(5) if n + m <= 4]
M = {pm: sp.Symbol(f"M_{pm[0]}{pm[1]}") for pm in pairs}


def expect_xu(poly):
    poly = sp.Poly(sp.expand(poly), x, u)
    return sum(c * M[(i, j)] for (i, j), c in poly.terms())


eqs = [M[(0, 0)] - 1] + [expect_xu(L_xu(x**n * u**m)) for (n, m) in pairs if (n, m) != (0, 0)]
solx = sp.solve(eqs, list(M.values()), dict=True)[0]
assert sp.simplify(solx[M[(2, 0)]] - sol[m_R] / d) == 0
assert sp.simplify(solx[M[(4, 0)]] - 3 * sol[m_R2] / (d * (d + 2))) == 0
assert sp.simplify(solx[M[(0, 4)]] - 3 / (d * (d + 2))) == 0
print("<x^2> = <r^2>/d and <x^4> = 3 <r^4>/(d(d+2)) from the mixed hierarchy   [verified, symbolic d]")
print(f"<x^4> = {sp.factor(solx[M[(4, 0)]])}")

# --------------------------------------------------------------------------------------------------
# 5. sedimentation tail
# --------------------------------------------------------------------------------------------------
header("5. sedimentation tail")
z, q, vs, beta = sp.symbols("z q v_s beta", positive=True)
f = sp.Function("f")
# 2D, theta from the z axis: p_z = cos(theta); stationary FP, x-homogeneous:
# 0 = -d_z[(v0 cos t - v_s) P] + D_t d_z^2 P + D_r d_t^2 P
P = sp.exp(-q * z) * f(t2)
fp = -sp.diff((v0 * sp.cos(t2) - vs) * P, z) + Dt * sp.diff(P, z, 2) + Dr * sp.diff(P, t2, 2)
ang = sp.expand(sp.simplify(fp * sp.exp(q * z) / Dr))
print(f"angular equation (2D): {ang} = 0")
target = sp.diff(f(t2), t2, 2) + ((Dt * q**2 - q * vs) / Dr + q * v0 / Dr * sp.cos(t2)) * f(t2)
assert sp.simplify(ang - target) == 0
# theta = 2 X, y(X) = f(2X): y'' = 4 f''  ->  y'' + (a - 2 qM cos 2X) y = 0
a_M = 4 * (Dt * q**2 - q * vs) / Dr
qM = -2 * q * v0 / Dr
X = sp.symbols("X", real=True)
yX = sp.Function("y")(X)
mathieu = sp.diff(yX, X, 2) + (a_M - 2 * qM * sp.cos(2 * X)) * yX
back = 4 * target.subs(f(t2), yX).subs(sp.Derivative(yX, t2, 2), sp.diff(yX, X, 2) / 4).subs(t2, 2 * X)
assert sp.simplify(sp.expand(back - mathieu)) == 0
print("theta = 2X maps it onto y'' + (a - 2 q_M cos 2X) y = 0 with")
print(f"  a = {a_M},  q_M = {qM}   (a_0 is even in q_M, so a = a_0(2 q v0/D_r));")
print("  2pi-periodic positive f in theta <-> pi-periodic ce_0 in X: ground branch a_0.")
# zero flux: J_z = Int (v0 cos t - v_s) P dt - D_t d_z Int P dt = 0 in the steady state with a wall
# in the tail P = exp(-q z) f(t): with F = Int f dt, C = Int cos(t) f dt, J_z = exp(-q z)(v0 C - v_s F + D_t q F)
C, F = sp.symbols("C F")
Jz = sp.expand(v0 * C - vs * F - Dt * (-q) * F)
pz = sp.simplify(sp.solve(Jz, C)[0] / F)
# the same follows from integrating the angular equation over t (Int f'' dt = 0):
assert sp.simplify(sp.solve((Dt * q**2 - q * vs) / Dr * F + q * v0 / Dr * C, C)[0] / F - pz) == 0
print(f"zero flux J_z = 0 in the tail: <p_z> = C/F = {pz}")
# small-beta series of eps_0(beta) (-lap_S - beta cos t) by the continued fraction of the
# tridiagonal matrix in the normalised Fourier (2D) / Legendre (3D) basis
eps = sp.Symbol("epsilon")
for dim in (2, 3):
    if dim == 2:
        diag = [sp.Integer(n) ** 2 for n in range(7)]
        off = [1 / sp.sqrt(2)] + [sp.Rational(1, 2)] * 6
    else:
        diag = [sp.Integer(n * (n + 1)) for n in range(7)]
        off = [sp.Integer(n + 1) / sp.sqrt((2 * n + 1) * (2 * n + 3)) for n in range(7)]
    tail = diag[6] - eps  # 7 modes: exact through beta^8 (beta^(2n) involves modes 0..n)
    for n in range(5, 0, -1):
        tail = diag[n] - eps - beta**2 * off[n] ** 2 / tail
    F = -eps - beta**2 * off[0] ** 2 / tail  # = 0 at the ground state (diag[0] = 0)
    cc = sp.symbols("c2 c4 c6 c8")
    ans = sum(c * beta ** (2 * i + 2) for i, c in enumerate(cc))
    ser = sp.series(F.subs(eps, ans), beta, 0, 10).removeO()
    cs = sp.solve([ser.coeff(beta, 2 * i + 2) for i in range(4)], cc, dict=True)[0]
    print(f"d={dim}: eps_0(beta) = " + " + ".join(f"({cs[c]}) beta^{2 * i + 2}" for i, c in enumerate(cc))
          + " + O(beta^10)")
    if dim == 2:  # a_0(h) = -h^2/2 + 7h^4/128 - 29h^6/2304 + 68687h^8/18874368 (DLMF 28.6.1), eps_0 = a_0(2 beta)/4
        h = 2 * beta
        a0 = -h**2 / 2 + sp.Rational(7, 128) * h**4 - sp.Rational(29, 2304) * h**6 + sp.Rational(68687, 18874368) * h**8
        assert sp.expand(a0 / 4 - ans.subs(cs)) == 0
        print("  = a_0(2 beta)/4 by the Mathieu series (DLMF 28.6.1)   [verified]")
    assert cs[cc[0]] == -sp.Rational(1, dim * (dim - 1))
# weak sedimentation: D_t q^2 - q v_s = D_r eps_0(q v0/D_r) ~ -q^2 v0^2/(d(d-1) D_r)
qs = sp.solve(sp.Eq(Dt * q**2 - q * vs, -Dr * (q * v0 / Dr) ** 2 / (d * (d - 1))), q)
print(f"leading order in v_s: lambda = 1/q = {sp.simplify(1 / [r for r in qs if r != 0][0])}"
      " = (D_t + v0^2/(d(d-1)D_r))/v_s")
