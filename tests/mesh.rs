//! The 3D meshes of surface faults (issue 24): spalls and worn profiles
//! carved into the loaded flank. Runs without Rerun:
//! `cargo test --no-default-features --test mesh`.

mod common;

use std::collections::{HashMap, HashSet};

use common::{preset, with};
use gearscope::config::Case;
use gearscope::gear::fault::{FaultKind, FaultMap, Spall, SpallShape, involute_arc_m};
use gearscope::gear::mesh::{self, GearMesh, MeshResolution};
use gearscope::gear::{GearPair, Member};

/// The mesh of `member` at the default resolution (16 flank points).
fn build(case: &Case, member: Member, faults: &FaultMap) -> GearMesh {
    let res = MeshResolution::auto(&case.pair, 16);
    mesh::build(&case.pair, member, faults, res)
}

/// The case's faults with every spall's depth set to 0: the same flank
/// points and layers as the carved mesh, nothing carved.
fn uncarved(case: &Case) -> FaultMap {
    let mut f = FaultMap::new(&case.faults);
    for spec in &mut f.faults {
        if let FaultKind::Spall(s) = &mut spec.kind {
            s.depth_m = 0.0;
        }
    }
    f
}

/// The only spall of a case.
fn spall(case: &Case) -> Spall {
    case.faults
        .iter()
        .find_map(|f| match f.kind {
            FaultKind::Spall(s) => Some(s),
            _ => None,
        })
        .expect("a spall")
}

/// Every edge of every triangle is shared by exactly two triangles, once
/// in each direction (closed and consistently wound), with the vertices
/// welded by position (the end faces have their own copies of the rim).
fn assert_closed(m: &GearMesh) {
    let mut weld: HashMap<[u32; 3], u32> = HashMap::new();
    let id: Vec<u32> = (m.positions.iter())
        .map(|p| {
            let n = weld.len() as u32;
            *weld.entry(p.map(f32::to_bits)).or_insert(n)
        })
        .collect();
    // Per undirected edge: (triangles, forward minus backward runs).
    let mut edges: HashMap<(u32, u32), (usize, i32)> = HashMap::new();
    for t in &m.triangles {
        for k in 0..3 {
            let (a, b) = (id[t[k] as usize], id[t[(k + 1) % 3] as usize]);
            assert_ne!(a, b, "a degenerate triangle");
            let e = edges.entry((a.min(b), a.max(b))).or_default();
            e.0 += 1;
            e.1 += if a < b { 1 } else { -1 };
        }
    }
    let open = edges.values().filter(|e| e.0 != 2).count();
    let same_way = edges.values().filter(|e| e.1 != 0).count();
    assert_eq!(open, 0, "edges not shared by two triangles");
    assert_eq!(same_way, 0, "edges run twice the same way");
}

/// Polar angle of vertex `i`.
fn angle(m: &GearMesh, i: usize) -> f64 {
    let p = m.positions[i];
    f64::from(p[1]).atan2(f64::from(p[0]))
}

/// (x − y) wrapped to (−π, π].
fn wrap(x: f64) -> f64 {
    let t = std::f64::consts::TAU;
    x - (x / t).round() * t
}

#[test]
fn the_seed_spall_is_carved_closed_and_removes_its_volume() {
    let c = preset("seed-spall");
    let faults = FaultMap::new(&c.faults);
    let carved = build(&c, Member::Pinion, &faults);
    let reference = build(&c, Member::Pinion, &uncarved(&c));
    let healthy = build(&c, Member::Pinion, &FaultMap::default());
    assert_closed(&carved);
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("spall.stl");
    carved.write_stl(&path).unwrap();
    let back = stl_io::read_stl(&mut std::fs::File::open(&path).unwrap()).unwrap();
    back.validate().expect("watertight, consistently wound");
    let res = MeshResolution::auto(&c.pair, 16);
    assert_eq!(
        mesh::vertex_count(&c.pair, Member::Pinion, &faults, res),
        carved.positions.len()
    );
    // The pit's volume, computed apart: transverse depth × involute arc
    // length × width share × face width (see `mesh::build`).
    let s = spall(&c);
    let b = c.pair.face_width_m;
    let pit = s.depth_m * s.length_m * s.width_fraction * b;
    let removed = reference.volume_m3() - carved.volume_m3();
    eprintln!(
        "vertices: healthy {}, carved {}; pit {pit:e} m³, removed {removed:e} m³ (vs the healthy mesh {:e})",
        healthy.positions.len(),
        carved.positions.len(),
        healthy.volume_m3() - carved.volume_m3()
    );
    assert!(
        (removed / pit - 1.0).abs() < 0.02,
        "removed {removed:e}, pit {pit:e}"
    );
    // The refinement alone changes the volume by much less than the pit.
    let refined = healthy.volume_m3() - reference.volume_m3();
    assert!(refined.abs() < 0.05 * pit, "refinement {refined:e}");
}

/// Every vertex of `carved` lies where the `reference` vertex of the same
/// index does, turned about the axis by the depth the spall gives at its
/// roll distance and axial fraction over the base radius, on the loaded
/// (counter-clockwise) flank of the spall's tooth only.
fn assert_carved_by_depth(case: &Case, member: Member, tooth: u32) -> usize {
    let (pair, s) = (&case.pair, spall(case));
    let g = &pair.gears[member.index()];
    let faults = FaultMap::new(&case.faults);
    let carved = build(case, member, &faults);
    let reference = build(case, member, &uncarved(case));
    assert_closed(&carved);
    assert_eq!(carved.positions.len(), reference.positions.len());
    let mut n = 0;
    for i in 0..carved.positions.len() {
        let p = reference.positions[i];
        let (r, z) = (f64::from(p[0]).hypot(f64::from(p[1])), f64::from(p[2]));
        let u = z / pair.face_width_m;
        let centre = mesh::tooth_angle(pair, member, tooth) + mesh::section_twist(pair, member, z);
        let on_loaded = reference.vertex_tooth[i] == tooth
            && wrap(angle(&reference, i) - centre) > 0.0
            && r >= g.form_radius_m;
        let rb = g.base_radius_m;
        let expected = if on_loaded {
            s.depth_at(g, (r * r - rb * rb).sqrt(), u)
        } else {
            0.0
        };
        let got = wrap(angle(&reference, i) - angle(&carved, i)) * rb;
        assert!(
            (got - expected).abs() < 2e-8,
            "vertex {i} (r {r:e}, u {u:.3}): carved {got:e} m, spall {expected:e} m"
        );
        assert!((f64::from(carved.spall_m[i]) - expected).abs() < 1e-9);
        n += usize::from(expected > 0.0);
    }
    n
}

#[test]
fn carved_vertices_lie_the_spall_depth_below_the_involute_and_no_other_moves() {
    let c = preset("seed-spall");
    let n = assert_carved_by_depth(&c, Member::Pinion, 0);
    // The pit's inner edge points on its inner layers, and the flank's own
    // points inside it on the uniform layers between them.
    assert!(n >= 2 * 2 * 10, "{n} carved vertices");
}

/// The seed-spall case with the pit on gear tooth `tooth`.
fn on_gear(tooth: u32) -> Case {
    with("seed-spall", |t| {
        *t = t.replace(
            "on = \"pinion\"\ntooth = 0",
            &format!("on = \"gear\"\ntooth = {tooth}"),
        );
    })
}

#[test]
fn a_tooth_without_a_fault_keeps_every_vertex() {
    for (case, member, tooth) in [
        (preset("seed-spall"), Member::Pinion, 0),
        (on_gear(3), Member::Gear, 3),
    ] {
        let carved = build(&case, member, &FaultMap::new(&case.faults));
        let healthy = build(&case, member, &FaultMap::default());
        let key = |m: &GearMesh, i: usize| (m.positions[i].map(f32::to_bits), m.vertex_tooth[i]);
        let have: HashSet<_> = (0..carved.positions.len())
            .map(|i| key(&carved, i))
            .collect();
        let mut checked = 0;
        for i in 0..healthy.positions.len() {
            if healthy.vertex_tooth[i] != tooth {
                assert!(have.contains(&key(&healthy, i)), "vertex {i} moved");
                checked += 1;
            }
        }
        assert!(checked > healthy.positions.len() / 2);
        // The other wheel is built as if healthy.
        let other = match member {
            Member::Pinion => Member::Gear,
            Member::Gear => Member::Pinion,
        };
        let a = build(&case, other, &FaultMap::new(&case.faults));
        let b = build(&case, other, &FaultMap::default());
        assert_eq!(a.positions, b.positions);
        assert_eq!(a.triangles, b.triangles);
    }
}

/// At the pinion angle where pair `pair_index` touches at a carved vertex's
/// radius and axial position (the one nearest the spall's centre), that
/// vertex of the `reference` mesh lies on the contact point (the flank the
/// contact model loads) and its carved copy lies the depth into the wheel
/// along the line of action: returns (distance of the healthy vertex from
/// the contact, carved depth along the normal).
fn at_the_contact(case: &Case, member: Member, pair_index: i64) -> (f64, f64) {
    let (pair, s) = (&case.pair, spall(case));
    let i = member.index();
    let g = &pair.gears[i];
    let reference = build(case, member, &uncarved(case));
    let carved = build(case, member, &FaultMap::new(&case.faults));
    let polar = |m: &GearMesh, k: usize| {
        let p = m.positions[k].map(f64::from);
        (p[0].hypot(p[1]), p[2])
    };
    let k = (0..carved.positions.len())
        .filter(|&k| carved.spall_m[k] > 0.0)
        .min_by(|&a, &b| {
            let off = |k: usize| {
                let (r, z) = polar(&reference, k);
                ((r - s.centre_radius_m) / s.length_m).abs()
                    + (z / pair.face_width_m - s.centre_axial).abs()
            };
            off(a).total_cmp(&off(b))
        })
        .expect("a carved vertex");
    let (r, z) = polar(&reference, k);
    let rho = (r * r - g.base_radius_m.powi(2)).sqrt();
    let x1 = if i == 0 {
        rho
    } else {
        pair.line_of_action_m - rho
    };
    // for_each_slice: s0 = r_b1 θ − lead(z) tan β_b, s = s0 − J p_bt, x1 = ξ_start + s.
    let theta = (x1 - pair.roll_start_m
        + pair_index as f64 * pair.base_pitch_m
        + mesh::lead_axial(pair, z) * pair.base_helix_angle_rad.tan())
        / pair.gears[0].base_radius_m;
    let poses = mesh::mesh_poses(pair, theta);
    let (pose, origin) = match member {
        Member::Pinion => (poses.0, 0.0),
        Member::Gear => (poses.1, pair.centre_distance_m),
    };
    let place = |m: &GearMesh| -> [f64; 2] {
        let p = m.positions[k].map(f64::from);
        let (sn, cs) = pose.sin_cos();
        [origin + cs * p[0] - sn * p[1], sn * p[0] + cs * p[1]]
    };
    let c = pair.line_of_action_point(x1);
    let (p, q) = (place(&reference), place(&carved));
    let (t1, t2) = (
        pair.line_of_action_point(0.0),
        pair.line_of_action_point(pair.line_of_action_m),
    );
    let l = (t2[0] - t1[0]).hypot(t2[1] - t1[1]);
    let n = [(t2[0] - t1[0]) / l, (t2[1] - t1[1]) / l];
    // Into the wheel: towards T1 for the pinion, towards T2 for the gear.
    let sign = if i == 0 { -1.0 } else { 1.0 };
    let along = sign * ((q[0] - p[0]) * n[0] + (q[1] - p[1]) * n[1]);
    ((p[0] - c[0]).hypot(p[1] - c[1]), along)
}

#[test]
fn the_pit_is_cut_into_the_flank_the_contact_model_loads_on_either_wheel() {
    for (case, member, pair_index) in [
        (preset("seed-spall"), Member::Pinion, 0),
        (on_gear(3), Member::Gear, 3),
    ] {
        let d = spall(&case).depth_m;
        let (off, along) = at_the_contact(&case, member, pair_index);
        eprintln!("{member:?}: healthy vertex {off:e} m off the contact, carved {along:e} m in");
        assert!(
            off < 2e-6,
            "{member:?}: the healthy flank misses the contact by {off:e} m"
        );
        assert!(
            (along / d - 1.0).abs() < 0.02,
            "{member:?}: carved {along:e} m, depth {d:e}"
        );
    }
    // And on the gear the carving follows the spall's depth vertex by vertex.
    assert!(assert_carved_by_depth(&on_gear(3), Member::Gear, 3) >= 40);
}

#[test]
fn an_elliptical_pit_removes_a_quarter_circle_share_of_its_rectangle() {
    let c = with("seed-spall", |t| {
        *t = t.replace(
            "spall_shape = \"rectangular\"",
            "spall_shape = \"elliptical\"",
        );
    });
    let s = spall(&c);
    assert_eq!(s.shape, SpallShape::Elliptical);
    let carved = build(&c, Member::Pinion, &FaultMap::new(&c.faults));
    let reference = build(&c, Member::Pinion, &uncarved(&c));
    assert_closed(&carved);
    let pit = std::f64::consts::FRAC_PI_4
        * s.depth_m
        * s.length_m
        * s.width_fraction
        * c.pair.face_width_m;
    let removed = reference.volume_m3() - carved.volume_m3();
    eprintln!("ellipse: removed {removed:e} m³, π/4 d L w b {pit:e} m³");
    // A grid of eighths follows the rim to within a few per cent of the area.
    assert!(
        (removed / pit - 1.0).abs() < 0.08,
        "removed {removed:e}, ellipse {pit:e}"
    );
}

#[test]
fn a_worn_profile_is_carved_over_the_active_profile_by_its_depth() {
    let c = with("seed-spall", |t| {
        let i = t.find("\n[[fault]]").unwrap();
        let j = t.find("\n[stated]").unwrap();
        t.replace_range(
            i..j,
            "\n[[fault]]\nname = \"wear\"\nkind = \"wear\"\non = \"gear\"\ntooth = 5\nwear_depth_um = 20.0\n",
        );
    });
    let pair: &GearPair = &c.pair;
    let faults = FaultMap::new(&c.faults);
    let carved = build(&c, Member::Gear, &faults);
    let healthy = build(&c, Member::Gear, &FaultMap::default());
    assert_closed(&carved);
    let g = &pair.gears[1];
    let rb = g.base_radius_m;
    let mut n = 0;
    for i in 0..carved.positions.len() {
        let w = f64::from(carved.wear_m[i]);
        if w == 0.0 {
            continue;
        }
        assert_eq!(carved.vertex_tooth[i], 5);
        let p = carved.positions[i].map(f64::from);
        let r = p[0].hypot(p[1]);
        let rho = (r * r - rb * rb).sqrt();
        let expected = faults.wear_depth(pair, Member::Gear, 5, rho);
        // The radius read back from f32 positions, the depth stored in f32.
        assert!((w - expected).abs() < 1e-10, "{w:e} vs {expected:e}");
        n += 1;
    }
    assert!(n > 0);
    // The removed volume: ∫ h dS over the active profile, times b.
    let [lo, hi] = gearscope::gear::fault::Wear::active_roll_m(pair, 1);
    let steps = 4000;
    let area: f64 = (0..steps)
        .map(|k| {
            let rho = lo + (hi - lo) * (k as f64 + 0.5) / steps as f64;
            let ds = involute_arc_m(rb, rho + 0.5 * (hi - lo) / steps as f64)
                - involute_arc_m(rb, rho - 0.5 * (hi - lo) / steps as f64);
            faults.wear_depth(pair, Member::Gear, 5, rho) * ds
        })
        .sum();
    let expected = area * pair.face_width_m;
    let reference = {
        // The same flank points without the carving: the wear at 0 µm.
        let mut f = faults.clone();
        if let FaultKind::Wear(w) = &mut f.faults[0].kind {
            w.depth_m = 0.0;
        }
        build(&c, Member::Gear, &f)
    };
    let removed = reference.volume_m3() - carved.volume_m3();
    eprintln!(
        "wear: vertices healthy {} carved {}; removed {removed:e} m³, ∫h dS b {expected:e} m³",
        healthy.positions.len(),
        carved.positions.len()
    );
    // Linear between the points (an eighth of the profile): within 5 %.
    assert!(
        (removed / expected - 1.0).abs() < 0.05,
        "{removed:e} vs {expected:e}"
    );
}
