"""The FE check of gearscope's potential-energy tooth compliances (issue 16).

    python fe_check.py --gearscope BIN [--h-mm 0.4 0.2 0.1] [--out FILE]
                       [--positions N] [--band]
                       [--traction-free-crack] [--load-crack-faces]

1. Writes a run file: the `seed-spur` preset (19-tooth pinion of the Alberta
   pair) with its fault replaced by straight root cracks at 45 deg, depths
   0.5-2.5 mm, from both starts (`critical_section`, `involute_start`), and a
   break at half the tooth height; calls `BIN geometry FILE --profile-json`.
2. Meshes the whole pinion body from the exported outline for each element
   size h (P2 triangles, size h over tooth 0, h/8 at a crack tip), clamps the
   bore and computes the compliance at each position: healthy, each crack
   (its faces in frictionless unilateral contact and never under the load
   patch, as in the Rust FE; --traction-free-crack --load-crack-faces gives
   the model before issue 23), the broken stump (positions below the break
   radius), and the foundation share (tooth 0 made rigid).
3. Prints the tables PE vs FE and writes them (with the mesh sizes, the
   element and dof counts) as JSON to --out.
4. With --band, exits 1 when PE and FE (finest h) disagree beyond the bands
   of `BANDS` (the same ones the Rust test `tests/fe_reference.rs` uses).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

import numpy as np

import gear_fe

DEPTHS_MM = [0.5, 1.0, 1.5, 2.0, 2.5]
STARTS = ["critical_section", "involute_start"]
CRACK_ANGLE_DEG = 45.0
BREAK_REMAINING = 0.5

# Agreement bands, PE against FE, the same as tests/fe_reference.rs (the
# reasons are written there and in the README, "PE against FE").
BANDS = {
    # |c_PE / c_FE - 1|, healthy tooth + foundation along the path.
    "healthy_ratio": 0.12,
    # |c_Sainsot / c_FE,rigid tooth - 1|, the foundation alone.
    "foundation_ratio": 0.12,
    # |c_PE / c_FE - 1|, the broken stump.
    "broken_ratio": 0.12,
    # loss_PE / loss_FE (loss = 1 - c_healthy / c_cracked) where loss_FE > 2 %:
    # the PE crack model has no crack-mouth rotation and a healthy foundation,
    # so it must lose less than the FE, but not much less.
    "crack_share": (0.15, 1.05),
    "crack_min_fe_loss": 0.02,
}


# The crack faces (issue 23): by default in frictionless unilateral contact
# and outside the load patch, as in the Rust FE; --traction-free-crack and
# --load-crack-faces give the older model (both: the reference before issue 23).
CRACK_CONTACT = True
LOAD_CRACK_FACES = False


def run_file(gearscope, beam="real_profile"):
    base = subprocess.run([gearscope, "config", "--preset", "seed-spur"], check=True,
                          capture_output=True, text=True).stdout
    base = base.split("# A tooth broken off")[0]
    base = base.replace('tooth_beam = "real_profile"', f'tooth_beam = "{beam}"')
    parts = [base]
    for st in STARTS:
        for q in DEPTHS_MM:
            parts.append(f'\n[[fault]]\nname = "crack {q} mm {st}"\nkind = "crack"\non = "pinion"\n'
                         f'tooth = 0\ncrack_depth_mm = {q}\ncrack_angle_deg = {CRACK_ANGLE_DEG}\n'
                         f'crack_start = "{st}"\n')
    parts.append(f'\n[[fault]]\nname = "break at half height"\nkind = "breakage"\non = "pinion"\n'
                 f'tooth = 0\nremaining_height_at_start = {BREAK_REMAINING}\n'
                 f'remaining_height_at_end = {BREAK_REMAINING}\n')
    return "".join(parts)


def export(gearscope, positions, beam="real_profile"):
    with tempfile.TemporaryDirectory() as d:
        cfg = os.path.join(d, "fe-case.toml")
        out = os.path.join(d, "profile.json")
        with open(cfg, "w") as f:
            f.write(run_file(gearscope, beam))
        subprocess.run([gearscope, "geometry", cfg, "--profile-json", out,
                        "--profile-positions", str(positions)], check=True)
        with open(out) as f:
            return json.load(f)


def loss(c_h, c_c):
    """Stiffness loss 1 - k_cracked / k_healthy = 1 - c_healthy / c_cracked."""
    return 1.0 - c_h / c_c


def compute(x, hs):
    g = gear_fe.Gear(x)
    zone = (x["root_radius_m"] * 0.98, x["tip_radius_m"] * 1.01)
    pos = x["positions"]
    r_break = x["breaks"][0]["break_radius_m"]
    stump = [p for p in pos if p["broken"] is not None]
    res = []
    for h in hs:
        t0 = time.time()
        lvl = {"h_m": h}
        m, _ = g.mesh(h, flank_zone=zone)
        lvl["healthy"], lvl["healthy_dofs"] = gear_fe.compliances(g, m, pos)
        lvl["healthy_elements"] = int(m.t.shape[1])
        lvl["foundation"], _ = gear_fe.compliances(g, m, pos, rigid_tooth=True)
        lvl["healthy_plane_strain"], _ = gear_fe.compliances(g, m, pos, plane_strain=True)
        lvl["cracked"] = []
        for c in x["cracks"]:
            mc, slit = g.mesh(h, crack=c, flank_zone=zone)
            act = []
            cc, n = gear_fe.compliances(g, mc, pos, slit=slit, contact=CRACK_CONTACT,
                                        load_crack_faces=LOAD_CRACK_FACES, stats=act)
            lvl["cracked"].append({"name": c["name"], "compliance": cc, "dofs": n,
                                   "elements": int(mc.t.shape[1]), "pairs_in_contact": act})
        mb, _ = g.mesh(h, r_break=r_break, flank_zone=zone)
        lvl["broken"], lvl["broken_dofs"] = gear_fe.compliances(g, mb, stump)
        lvl["seconds"] = time.time() - t0
        print(f"h = {h*1e3:.3f} mm: {lvl['healthy_elements']} elements, {lvl['healthy_dofs']} dofs (healthy), "
              f"{lvl['seconds']:.1f} s", flush=True)
        res.append(lvl)
    return res


def tables(x, res, x_tian=None):
    fine = res[-1]
    pos = x["positions"]
    rows = {"healthy": [], "cracks": [], "broken": []}
    print("\nhealthy tooth + foundation (m^2/N per unit width), PE beside FE (finest h):")
    print(" r_c mm   PE total   FE total   PE/FE   PE found.  FE found.")
    for i, p in enumerate(pos):
        pe = p["healthy"]["total"]
        fe = fine["healthy"][i]
        rows["healthy"].append({"contact_radius_m": p["contact_radius_m"], "pe_total": pe, "fe_total": fe,
                                "pe_foundation": p["healthy"]["fillet_foundation"],
                                "fe_foundation": fine["foundation"][i]})
        print(f" {p['contact_radius_m']*1e3:6.3f}  {pe:.3e}  {fe:.3e}  {pe/fe:6.3f}  "
              f"{p['healthy']['fillet_foundation']:.3e}  {fine['foundation'][i]:.3e}")
    mid = len(pos) // 2
    print(f"\ncrack at 45 deg: stiffness loss at r_c = {pos[mid]['contact_radius_m']*1e3:.3f} mm "
          "(mid path) and its largest over the path, PE beside FE:")
    for j, c in enumerate(x["cracks"]):
        pe_l = [loss(p["healthy"]["total"], p["cracked"][j]["total"]) for p in pos]
        fe_l = [loss(fine["healthy"][i], fine["cracked"][j]["compliance"][i]) for i in range(len(pos))]
        rows["cracks"].append({"name": c["name"], "depth_m": c["depth_m"], "start": c["start"],
                               "pe_loss": pe_l, "fe_loss": fe_l})
        if os.environ.get("FE_SHARES"):
            print("   shares", " ".join(f"{a/b:.2f}" if b > 0.02 else "-" for a, b in zip(pe_l, fe_l)))
        tian = ""
        if x_tian is not None:
            tl = [loss(p["healthy"]["total"], p["cracked"][j]["total"]) for p in x_tian["positions"]]
            rows["cracks"][-1]["pe_loss_involute_from_base_circle"] = tl
            tian = f"   (base-circle beam: mid {tl[mid]*100:5.1f} %, max {max(tl)*100:5.1f} %)"
        print(f" {c['name']:<32} mid PE {pe_l[mid]*100:5.1f} %  FE {fe_l[mid]*100:5.1f} %   "
              f"max PE {max(pe_l)*100:5.1f} %  FE {max(fe_l)*100:5.1f} %{tian}")
    print(f"\nbroken stump (r_break = {x['breaks'][0]['break_radius_m']*1e3:.3f} mm):")
    k = 0
    for p in pos:
        if p["broken"] is None:
            continue
        pe = p["broken"]["total"]
        fe = fine["broken"][k]
        rows["broken"].append({"contact_radius_m": p["contact_radius_m"], "pe_total": pe, "fe_total": fe,
                               "fe_healthy": fine["healthy"][pos.index(p)]})
        print(f" {p['contact_radius_m']*1e3:6.3f}  PE {pe:.3e}  FE {fe:.3e}  PE/FE {pe/fe:6.3f}  "
              f"(FE healthy {fine['healthy'][pos.index(p)]:.3e})")
        k += 1
    if len(res) > 1:
        print("\nmesh convergence (relative change of the compliance from the previous h, largest over positions):")
        for a, b in zip(res, res[1:]):
            dh = max(abs(q / p - 1) for p, q in zip(a["healthy"], b["healthy"]))
            dc = max(abs(q / p - 1) for ca, cb in zip(a["cracked"], b["cracked"])
                     for p, q in zip(ca["compliance"], cb["compliance"]))
            db = max([abs(q / p - 1) for p, q in zip(a["broken"], b["broken"])] or [0])
            print(f" h {a['h_m']*1e3:.3f} -> {b['h_m']*1e3:.3f} mm: healthy {dh*100:.3f} %, "
                  f"cracked {dc*100:.3f} %, broken {db*100:.3f} %")
    return rows


def check(rows):
    bad = []
    for r in rows["healthy"]:
        if abs(r["pe_total"] / r["fe_total"] - 1) > BANDS["healthy_ratio"]:
            bad.append(f"healthy at r_c = {r['contact_radius_m']*1e3:.3f} mm: PE/FE = {r['pe_total']/r['fe_total']:.3f}")
        if abs(r["pe_foundation"] / r["fe_foundation"] - 1) > BANDS["foundation_ratio"]:
            bad.append(f"foundation at r_c = {r['contact_radius_m']*1e3:.3f} mm: "
                       f"PE/FE = {r['pe_foundation']/r['fe_foundation']:.3f}")
    lo, hi = BANDS["crack_share"]
    for c in rows["cracks"]:
        for a, b in zip(c["pe_loss"], c["fe_loss"]):
            if b > BANDS["crack_min_fe_loss"] and not lo <= a / b <= hi:
                bad.append(f"{c['name']}: loss PE {a*100:.1f} % vs FE {b*100:.1f} %")
    for r in rows["broken"]:
        if abs(r["pe_total"] / r["fe_total"] - 1) > BANDS["broken_ratio"]:
            bad.append(f"broken at r_c = {r['contact_radius_m']*1e3:.3f} mm: PE/FE = {r['pe_total']/r['fe_total']:.3f}")
    return bad


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gearscope", default=os.environ.get("GEARSCOPE", "gearscope"))
    ap.add_argument("--h-mm", type=float, nargs="+", default=[0.4, 0.2, 0.1])
    ap.add_argument("--positions", type=int, default=9)
    ap.add_argument("--out")
    ap.add_argument("--band", action="store_true")
    ap.add_argument("--traction-free-crack", action="store_true",
                    help="crack faces traction-free (may overlap) instead of in frictionless contact")
    ap.add_argument("--load-crack-faces", action="store_true",
                    help="the load patch takes the crack faces near the load point too")
    a = ap.parse_args()
    global CRACK_CONTACT, LOAD_CRACK_FACES
    CRACK_CONTACT = not a.traction_free_crack
    LOAD_CRACK_FACES = a.load_crack_faces
    x = export(a.gearscope, a.positions)
    x_tian = export(a.gearscope, a.positions, "involute_from_base_circle")
    res = compute(x, [h * 1e-3 for h in a.h_mm])
    rows = tables(x, res, x_tian)
    if a.out:
        doc = {
            "produced_by": "scripts/fe/fe_check.py (gear_fe.py, femcore.py): scikit-fem P2 triangles, "
                           "plane stress, triangle meshes of the whole pinion from `gearscope geometry "
                           "--profile-json`; seed-spur pinion, cracks at 45 deg, break at half height; crack faces "
                           + ("in frictionless unilateral contact (node-to-node, vertices and P2 mid-side "
                              "nodes)" if CRACK_CONTACT else "traction-free (may overlap)")
                           + (", loaded by the patch near the mouth" if LOAD_CRACK_FACES
                              else ", never loaded (the patch leaves them out)"),
            "command": "python scripts/fe/fe_check.py --gearscope BIN --h-mm "
                       + " ".join(str(h) for h in a.h_mm) + f" --positions {a.positions}"
                       + (" --traction-free-crack" if not CRACK_CONTACT else "")
                       + (" --load-crack-faces" if LOAD_CRACK_FACES else ""),
            "crack_faces": {"contact": CRACK_CONTACT, "loaded": LOAD_CRACK_FACES},
            "mesh": [{"h_m": r["h_m"], "elements": r["healthy_elements"], "dofs": r["healthy_dofs"]}
                     for r in res],
            "patch_half_width_m": gear_fe.PATCH_HALF_WIDTH_M,
            "bands": BANDS,
            "youngs_modulus_pa": x["youngs_modulus_pa"],
            "poisson_ratio": x["poisson_ratio"],
            "crack_angle_deg": CRACK_ANGLE_DEG,
            "break_remaining_height": BREAK_REMAINING,
            "contact_radius_m": [p["contact_radius_m"] for p in x["positions"]],
            "fe_healthy": res[-1]["healthy"],
            "fe_foundation_rigid_tooth": res[-1]["foundation"],
            "fe_healthy_plane_strain": res[-1]["healthy_plane_strain"],
            "fe_cracked": [{"depth_m": c["depth_m"], "start": c["start"], "compliance": f["compliance"],
                            "pairs_in_contact": f["pairs_in_contact"]}
                           for c, f in zip(x["cracks"], res[-1]["cracked"])],
            "fe_broken": {"break_radius_m": x["breaks"][0]["break_radius_m"],
                          "contact_radius_m": [p["contact_radius_m"] for p in x["positions"]
                                               if p["broken"] is not None],
                          "compliance": res[-1]["broken"]},
            "convergence": [{"h_m": r["h_m"], "healthy": r["healthy"], "foundation": r["foundation"],
                             "cracked": [c["compliance"] for c in r["cracked"]], "broken": r["broken"]}
                            for r in res],
            "pe_at_run": rows,
        }
        tmp = a.out + ".tmp"
        with open(tmp, "w") as f:
            json.dump(doc, f, indent=1, default=lambda o: o.item() if hasattr(o, "item") else str(o))
        os.replace(tmp, a.out)
    if a.band:
        bad = check(rows)
        if bad:
            print("\nPE and FE disagree beyond the bands:", *bad, sep="\n  ")
            return 1
        print("\nPE and FE agree within the bands", BANDS)
    return 0


if __name__ == "__main__":
    sys.exit(main())
