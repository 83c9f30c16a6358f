"""2-D plane-stress FE of the whole pinion body from gearscope's own profile
(`gearscope geometry --profile-json`), clamped at the bore, loaded along the
line of action over a small Hertz-like patch; the tooth compliance is the
displacement along the load of the point where the force line crosses tooth
0's centreline, per unit force per unit face width (m^2/N), as the beam
models measure it.

Variants of tooth 0: healthy; cracked (a slit: the crack segment is a mesh
constraint, then its nodes, all but the tip, are duplicated for the elements
on one side, giving two coincident faces in frictionless unilateral contact,
never loaded by the patch, as in the Rust FE; `compliances(contact=False,
load_crack_faces=True)` gives the older traction-free, loaded faces); broken (the tooth cut
along the circle r = r_break, the break radius of gearscope's BreakLine).
The split tooth / foundation: the same load with tooth 0 above the root circle
made 1000 times stiffer gives the foundation's share.
"""

import numpy as np
import triangle

import femcore

# Half width of the load patch (m). The Hertz half width of the seed pair at
# 500 N m is about b = sqrt(4 F' R / (pi E*)) = 0.3 mm; the compliance at the
# centreline is insensitive to it (Saint-Venant); the pressure is elliptic.
PATCH_HALF_WIDTH_M = 0.25e-3


def resample(poly, h):
    """Resample an open polyline (n, 2) to spacing <= h, keeping its ends."""
    seg = np.linalg.norm(np.diff(poly, axis=0), axis=1)
    s = np.concatenate([[0], np.cumsum(seg)])
    n = max(1, int(np.ceil(s[-1] / h)))
    t = np.linspace(0, s[-1], n + 1)
    return np.column_stack([np.interp(t, s, poly[:, 0]), np.interp(t, s, poly[:, 1])])


class Gear:
    def __init__(self, export):
        self.x = export
        self.z = export["teeth"]
        self.rf = export["root_radius_m"]
        self.ra = export["tip_radius_m"]
        self.rbore = export["bore_radius_m"]
        self.e = export["youngs_modulus_pa"]
        self.nu = export["poisson_ratio"]
        pol = np.array(export["tooth_outline_polar"])
        self.tooth = np.column_stack([pol[:, 0] * np.cos(pol[:, 1]), pol[:, 0] * np.sin(pol[:, 1])])

    def outline(self, h_fine, h_far, h_flank, crack=None, r_break=None, flank_zone=None):
        """Closed outer boundary (n, 2), the crack start's index or None."""
        pts = []
        start_idx = None
        pitch = 2 * np.pi / self.z
        for k in range(self.z):
            poly = self.tooth.copy()
            kk = min(k, self.z - k)
            if k == 0:
                if r_break is not None:
                    poly = clip_tooth(poly, r_break)
                # Fine on the loaded flank (y > 0) where loads and the crack are.
                r = np.hypot(poly[:, 0], poly[:, 1])
                parts = split_runs(poly, (poly[:, 1] > 0) & (r > flank_zone[0]) & (r < flank_zone[1]))
                out = []
                for sub, fine in parts:
                    out.append(resample(sub, h_flank if fine else h_fine))
                poly = np.vstack([o if i == 0 else o[1:] for i, o in enumerate(out)])
                if crack is not None:
                    s = np.array(crack["start_m"])
                    i = int(np.argmin(np.linalg.norm(poly - s, axis=1)))
                    poly[i] = s
                    start_idx_local = i
            elif kk == 1:
                poly = resample(poly, h_fine * 2)
            else:
                poly = resample(poly, h_far)
            c, s_ = np.cos(k * pitch), np.sin(k * pitch)
            poly = poly @ np.array([[c, s_], [-s_, c]])
            if k == 0 and crack is not None:
                start_idx = start_idx_local
            # consecutive teeth share the mid-space point: drop the last
            pts.append(poly[:-1])
        return np.vstack(pts), start_idx

    def mesh(self, h, crack=None, r_break=None, flank_zone=None):
        """P1 triangle mesh (MeshTri) and, if cracked, the slit: a dict of
        its start, tip, normal and (original, duplicate) vertex pairs."""
        h_far = 4 * h
        h_flank = min(h / 4, 0.1e-3)
        outer, si = self.outline(h, h_far, h_flank, crack, r_break, flank_zone)
        nb = max(24, int(2 * np.pi * self.rbore / (2 * h)))
        ang = np.linspace(0, 2 * np.pi, nb, endpoint=False)
        bore = np.column_stack([self.rbore * np.cos(ang), self.rbore * np.sin(ang)])
        v = np.vstack([outer, bore])
        no = len(outer)
        seg = [[i, (i + 1) % no] for i in range(no)] + [[no + i, no + (i + 1) % nb] for i in range(nb)]
        h_tip = h / 8
        if crack is not None:
            s = np.array(crack["start_m"])
            t = np.array(crack["tip_m"])
            n = max(4, int(np.ceil(np.linalg.norm(t - s) / h_tip)))
            line = s + (t - s) * np.linspace(0, 1, n + 1)[1:, None]
            base = len(v)
            v = np.vstack([v, line])
            seg += [[si, base]] + [[base + i, base + i + 1] for i in range(n - 1)]
        geo = {"vertices": v, "segments": np.array(seg), "holes": np.array([[0.0, 0.0]])}
        t0 = triangle.triangulate(geo, f"pq30a{0.43 * (h_far) ** 2:.3e}")
        # Refine: element size h within the zone of tooth 0, growing away from it,
        # h/8 within 0.3 mm of a crack tip.
        cen = t0["vertices"][t0["triangles"]].mean(axis=1)
        r = np.hypot(cen[:, 0], cen[:, 1])
        th = np.abs(np.arctan2(cen[:, 1], cen[:, 0]))
        zone_th = 1.2 * np.pi / self.z
        d_ang = np.maximum(0, th - zone_th) * r
        d_rad = np.maximum(0, (self.rf - 3 * (self.ra - self.rf)) - r)
        size = np.minimum(h + 0.5 * np.hypot(d_ang, d_rad), h_far)
        if crack is not None:
            dt = np.linalg.norm(cen - np.array(crack["tip_m"]), axis=1)
            size = np.where(dt < 0.3e-3, np.minimum(size, h_tip * 2), size)
            size = np.where(dt < 0.1e-3, np.minimum(size, h_tip), size)
        t0["triangle_max_area"] = (0.43 * size ** 2)[:, None]
        t1 = triangle.triangulate(t0, "rpq30a")
        mesh = femcore.from_triangle(t1)
        slit = None
        if crack is not None:
            s, t = np.array(crack["start_m"]), np.array(crack["tip_m"])
            mesh, pairs = open_slit(mesh, s, t)
            d = (t - s) / np.linalg.norm(t - s)
            slit = {"start": s, "tip": t, "pairs": pairs, "normal": np.array([-d[1], d[0]])}
        return mesh, slit


def split_runs(poly, mask):
    """Split a polyline into runs of equal mask value, sharing end points."""
    out = []
    i0 = 0
    for i in range(1, len(poly)):
        if mask[i] != mask[i0] or i == len(poly) - 1:
            out.append((poly[i0:i + 1], bool(mask[i0])))
            i0 = i
    return out


def clip_tooth(poly, r_break):
    """Remove the material of one tooth outline above r_break (arc at r_break)."""
    r = np.hypot(poly[:, 0], poly[:, 1])
    above = r > r_break
    if not above.any():
        return poly
    i0 = int(np.argmax(above))
    i1 = len(r) - 1 - int(np.argmax(above[::-1]))

    def cross(a, b):
        ra, rb_ = np.hypot(*a), np.hypot(*b)
        w = (r_break - ra) / (rb_ - ra)
        p = a + w * (b - a)
        return p / np.hypot(*p) * r_break

    pa = cross(poly[i0 - 1], poly[i0])
    pb = cross(poly[i1 + 1], poly[i1])
    a0, a1 = np.arctan2(pa[1], pa[0]), np.arctan2(pb[1], pb[0])
    arc_t = np.linspace(a0, a1, 60)
    arc = np.column_stack([r_break * np.cos(arc_t), r_break * np.sin(arc_t)])
    return np.vstack([poly[:i0], arc, poly[i1 + 1:]])


def open_slit(mesh, s, t):
    """Duplicate the nodes on the segment s-t (all but the tip t) for the
    elements on the side of the segment's normal n = (-d_y, d_x). Returns the
    mesh and the (original, duplicate) vertex pairs; the duplicate is on the
    normal's side."""
    from skfem import MeshTri
    p = mesh.p.copy()
    tri = mesh.t.copy()
    d = (t - s) / np.linalg.norm(t - s)
    nrm = np.array([-d[1], d[0]])
    rel = p.T - s
    along = rel @ d
    off = rel @ nrm
    L = np.linalg.norm(t - s)
    on = np.where((np.abs(off) < 1e-9 * L + 1e-12) & (along > -1e-12) & (along < L * (1 - 1e-9)))[0]
    cen = p[:, tri].mean(axis=1)
    side = ((cen.T - s) @ nrm) > 0
    new = {}
    for node in on:
        new[node] = p.shape[1] + len(new)
    p = np.hstack([p, p[:, on]])
    for j in range(3):
        for node, nn in new.items():
            m = (tri[j] == node) & side
            tri[j, m] = nn
    return MeshTri(p, tri), sorted(new.items())


def slit_gap_operator(mesh, basis, slit):
    """The gap operator C (sparse, pairs x dofs) of a slit's faces: one row
    per duplicated geometric point, g = (u_b - u_a) . n with a on the side
    opposite the normal n = (-d_y, d_x), b its duplicate on n's side (the
    Rust FE's gap, src/fe/solve.rs `gap_operator`). With P2 (ElementTriP2)
    the dofs are at the vertices and at the facet midpoints, so the points
    are the duplicated vertices (all on the slit but the tip, which is not
    duplicated) and the midpoints of the slit's facets, each facet being
    present twice after `open_slit` (the two faces' facets have different
    vertices, the one at the tip shares the tip)."""
    from scipy.sparse import coo_matrix
    nrm = np.array(slit["normal"])
    vmap = dict(slit["pairs"])
    pairs = [(basis.nodal_dofs[:, a], basis.nodal_dofs[:, b]) for a, b in slit["pairs"]]
    s, t = np.array(slit["start"]), np.array(slit["tip"])
    L = np.linalg.norm(t - s)
    d = (t - s) / L
    rel = mesh.p.T - s
    online = (np.abs(rel @ nrm) < 1e-9 * L + 1e-12) & (rel @ d > -1e-12) & (rel @ d < L * (1 + 1e-9))
    fac = mesh.facets
    on_f = np.where(online[fac[0]] & online[fac[1]])[0]
    key = {tuple(sorted(fac[:, k])): k for k in on_f}
    dup = set(vmap.values())
    for k in on_f:
        i, j = fac[:, k]
        if i in dup or j in dup:
            continue  # a b-side facet: found from its a-side twin
        kb = key.get(tuple(sorted((vmap.get(i, i), vmap.get(j, j)))))
        if kb is None or kb == k:
            raise RuntimeError("slit facet without its twin")
        pairs.append((basis.facet_dofs[:, k], basis.facet_dofs[:, kb]))
    rows, cols, vals = [], [], []
    for r, (da, db) in enumerate(pairs):
        for comp in range(2):
            rows += [r, r]
            cols += [db[comp], da[comp]]
            vals += [nrm[comp], -nrm[comp]]
    return coo_matrix((vals, (rows, cols)), shape=(len(pairs), basis.N)).tocsr()


def compliances(gear, mesh, positions, plane_strain=False, rigid_tooth=False, slit=None,
                contact=True, load_crack_faces=False, stats=None):
    """Compliance (m^2/N) at each position: displacement along the load of the
    centreline point per unit force per unit width; `positions` are export
    entries (load point, direction, centreline point). With `slit` (from
    `Gear.mesh` of a cracked tooth), as the Rust FE (src/fe/mod.rs
    `load_vector`, src/fe/solve.rs): the load patch leaves out the crack
    faces, and the faces are in frictionless unilateral contact
    (`slit_gap_operator`, `femcore.ContactSolve`). `contact=False` gives
    traction-free faces that may overlap, `load_crack_faces=True` a patch
    that takes every boundary facet near the load point, crack faces too:
    both together are the model that wrote tests/data/fe_reference.json
    before issue 23 (an involute-start crack's faces were loaded at the
    first positions and overlapped). `stats`, a list, gets per position the
    number of pairs in contact."""
    stiff = None
    if rigid_tooth:
        cen = mesh.p[:, mesh.t].mean(axis=1)
        r = np.hypot(cen[0], cen[1])
        th = np.abs(np.arctan2(cen[1], cen[0]))
        stiff = np.where((r > gear.rf) & (th < np.pi / gear.z))[0]
    basis, k = femcore.stiffness(mesh, gear.e, gear.nu, plane_strain, stiff, 1e3)
    bore_dofs = basis.get_dofs(lambda x: np.hypot(x[0], x[1]) < gear.rbore * (1 + 1e-6)).all()
    fac = femcore.Factored(k, bore_dofs)
    con = None
    if slit is not None and contact:
        con = femcore.ContactSolve(fac, slit_gap_operator(mesh, basis, slit))
    bf = mesh.boundary_facets()
    mid = mesh.p[:, mesh.facets[:, bf]].mean(axis=1)
    if slit is not None:
        # boundary facets on the crack faces (midpoint on the segment)
        s0, t0 = np.array(slit["start"]), np.array(slit["tip"])
        l0 = np.linalg.norm(t0 - s0)
        d0 = (t0 - s0) / l0
        rel = mid.T - s0
        off = np.abs(rel @ np.array([-d0[1], d0[0]]))
        along = rel @ d0
        on_slit = (off < 1e-9 * l0) & (along > -1e-12) & (along < l0)
    out = []
    a = PATCH_HALF_WIDTH_M
    for pos in positions:
        pc = np.array(pos["load_point_m"])
        dvec = np.array(pos["load_direction"])
        sel = (np.linalg.norm(mid.T - pc, axis=1) < a * 1.5) & (mid[1] > 0)
        if slit is not None and not load_crack_faces:
            sel &= ~on_slit
        near = bf[sel]

        def trac(x, pc=pc, dvec=dvec):
            s = np.sqrt((x[0] - pc[0]) ** 2 + (x[1] - pc[1]) ** 2) / a
            p = np.sqrt(np.clip(1 - s ** 2, 0, None))
            return np.array([dvec[0] * p, dvec[1] * p])

        f = femcore.traction_load(mesh, near, trac)
        res = np.array([f[0::2].sum(), f[1::2].sum()])
        f = f / (res @ dvec)  # unit resultant along the load
        if con is not None:
            u, n_act = con.solve(f)
        else:
            u, n_act = fac.solve(f), 0
        if stats is not None:
            stats.append(n_act)
        q = np.array(pos["centreline_point_m"])[:, None]
        uq = femcore.probe(basis, u, q)[:, 0]
        out.append(float(uq @ dvec))
    return out, basis.N
