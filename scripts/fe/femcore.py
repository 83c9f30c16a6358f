"""Shared finite-element pieces of the gearscope FE check (issue 16).

2-D linear elasticity with quadratic triangles (scikit-fem ElementTriP2),
plane stress by default: the Lamé constant is replaced by
lambda* = 2 lambda mu / (lambda + 2 mu) = E nu / (1 - nu^2)
(Timoshenko & Goodier, Theory of Elasticity, 3rd ed., §16). Plane stress is
chosen because the potential-energy beam integrals of gearscope use E (not
E/(1 - nu^2)) in bending and G = E / (2 (1 + nu)) in shear: the same
constitutive assumption. A wide spur tooth (b / m = 5 for the seed pair) is
closer to plane strain, which is stiffer by about 1 - nu^2 = 0.91 in the
bending-dominated part; `--plane-strain` gives that variant.
"""

import numpy as np
from scipy.sparse.linalg import splu
from skfem import (Basis, ElementTriP2, ElementVector, FacetBasis, LinearForm,
                   MeshTri, asm, condense, solve)
from skfem.models.elasticity import linear_elasticity


def lame(e, nu, plane_strain=False):
    """Lamé constants (lambda, mu); plane stress replaces lambda by lambda*."""
    lam = e * nu / ((1 + nu) * (1 - 2 * nu))
    mu = e / (2 * (1 + nu))
    if not plane_strain:
        lam = 2 * lam * mu / (lam + 2 * mu)
    return lam, mu


def stiffness(mesh, e, nu, plane_strain=False, stiff_elements=None, factor=1.0):
    """Assemble K for a P2 vector basis; elements in `stiff_elements` get
    `factor` times the modulus (used to make a tooth rigid)."""
    ev = ElementVector(ElementTriP2())
    basis = Basis(mesh, ev, intorder=4)
    lam, mu = lame(e, nu, plane_strain)
    k = asm(linear_elasticity(lam, mu), basis)
    if stiff_elements is not None and len(stiff_elements) and factor != 1.0:
        sub = Basis(mesh, ev, intorder=4, elements=stiff_elements)
        k = k + (factor - 1.0) * asm(linear_elasticity(lam, mu), sub)
    return basis, k


class Factored:
    """K with Dirichlet dofs removed, LU-factored once, many right-hand sides."""

    def __init__(self, k, fixed_dofs):
        n = k.shape[0]
        self.n = n
        self.free = np.setdiff1d(np.arange(n), fixed_dofs)
        kff = k[self.free][:, self.free].tocsc()
        self.lu = splu(kff)

    def solve(self, f):
        u = np.zeros(self.n)
        u[self.free] = self.lu.solve(f[self.free])
        return u


def probe(basis, u, points):
    """Displacement (2, npoints) at `points` (2, npoints)."""
    out = []
    for comp, (uc, bc) in enumerate(basis.split(u)):
        out.append(bc.probes(points) @ uc)
    return np.array(out)


def traction_load(mesh, facets, func, intorder=6):
    """Load vector of the traction `func(x) -> (2, ...)` over `facets`."""
    fb = FacetBasis(mesh, ElementVector(ElementTriP2()), facets=facets,
                    intorder=intorder)

    @LinearForm
    def lf(v, w):
        t = func(w.x)
        return t[0] * v[0] + t[1] * v[1]

    return asm(lf, fb)


def from_triangle(t):
    """MeshTri from a `triangle` result dict."""
    return MeshTri(t["vertices"].T.copy(), t["triangles"].T.copy())


def lcp(g, q, tol):
    """Solve the linear complementarity problem z >= 0, w = q + g z >= 0,
    z . w = 0 for a symmetric positive definite `g` (Cottle, Pang & Stone,
    The Linear Complementarity Problem, 1992, §1.1: for SPD g it has one
    solution). Block principal pivoting (Júdice & Pires, Comput. Oper. Res.
    21 (1994) 587-596): guess the active set, solve g_AA z_A = -q_A, move the
    infeasible indices across; when a block step does not reduce the number
    of infeasibilities three times in a row, one step of Murty's least-index
    rule (Murty, Linear Algebra Appl. 8 (1974) 65-83), which terminates
    finitely for a P-matrix (an SPD g is one)."""
    n = len(q)
    act = q < 0
    best, fails = n + 1, 0
    for _ in range(50 * n + 100):
        z = np.zeros(n)
        if act.any():
            ia = np.where(act)[0]
            z[ia] = np.linalg.solve(g[np.ix_(ia, ia)], -q[ia])
        w = q + g @ z
        bad = (act & (z < -tol)) | (~act & (w < -tol))
        nbad = int(bad.sum())
        if nbad == 0:
            return np.where(act, np.maximum(z, 0.0), 0.0)
        if nbad < best:
            best, fails = nbad, 0
            act = act ^ bad
        elif fails < 3:
            fails += 1
            act = act ^ bad
        else:
            i = int(np.where(bad)[0].max())
            act[i] = not act[i]
    raise RuntimeError("lcp: no convergence")


class ContactSolve:
    """Frictionless unilateral contact of duplicated node pairs on a factored
    K (Kikuchi & Oden, Contact Problems in Elasticity, SIAM 1988, ch. 6, the
    node-to-node form): gaps g = C u >= 0 (rows of C: (u_b - u_a) . n for each
    pair, n the slit normal pointing to b's side), multipliers lambda >= 0,
    lambda g = 0, K u = f + C^T lambda. With u0 = K^-1 f and W = K^-1 C^T,
    g = g0 + G lambda, G = C W (SPD): an LCP in lambda (`lcp`), as the Rust
    FE does (src/fe/solve.rs: W on the same factor, then the LCP). Only the
    columns of W for pairs that ever take part are solved (the candidate
    set grows from the pairs with g0 < 0 by the ones the LCP on it leaves
    overlapping), cached across loads."""

    def __init__(self, fac, c):
        self.fac = fac
        self.c = c.tocsr()
        self.w = {}

    def columns(self, idx):
        need = [i for i in idx if i not in self.w]
        if need:
            rhs = np.zeros((self.fac.n, len(need)))
            ct = self.c[need].toarray().T
            rhs[self.fac.free] = ct[self.fac.free]
            sol = np.zeros_like(rhs)
            sol[self.fac.free] = self.fac.lu.solve(rhs[self.fac.free])
            for k, i in enumerate(need):
                self.w[i] = sol[:, k]
        return np.column_stack([self.w[i] for i in idx])

    def solve(self, f):
        u0 = self.fac.solve(f)
        g0 = self.c @ u0
        scale = max(np.abs(g0).max(), 1e-300)
        tol = 1e-10 * scale
        cand = list(np.where(g0 < -tol)[0])
        if not cand:
            return u0, 0
        while True:
            w = self.columns(cand)
            gs = self.c @ w  # G[:, cand]
            lam = lcp(gs[cand], g0[cand], 1e-12 * scale)
            g = g0 + gs @ lam
            more = [i for i in np.where(g < -tol)[0] if i not in set(cand)]
            if not more:
                return u0 + w @ lam, int((lam > 0).sum())
            cand = cand + more
