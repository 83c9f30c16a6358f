//! The pieces of a run that depend on the geometry (solids, mass
//! properties, mesh stiffness) or on the geometry and the torque (gap tables,
//! static loaded contact), and the [`Cache`] that shares them between runs.

use std::sync::{Arc, Mutex, OnceLock};

use super::LoadedStatic;
use super::gaps::{gap_model, gap_tables_of};
use crate::config::Case;
use crate::gear::Member;
use crate::gear::fault::FaultMap;
use crate::gear::mass::{self, BodyProps};
use crate::gear::mesh::{self, GearMesh, MeshResolution};
use crate::stiffness::{self, StiffnessReport};

/// The solids, their mass properties and the mesh stiffness of a case: what
/// depends on the gear pair, its material, the model options and the faults,
/// not on the speed, the torque or the dynamics.
#[derive(Debug)]
pub struct Geometry {
    pub stiffness: Arc<StiffnessReport>,
    pub bodies: [BodyProps; 2],
}

/// The loaded mesh law's gap tables (healthy, faulty) and the static loaded
/// contact at the run torque: what depends on the geometry, the
/// modifications and the torque, not on the speed or the dynamics.
#[derive(Debug)]
pub struct Contact {
    pub healthy: stiffness::loaded::GapTable,
    pub faulty: Option<stiffness::loaded::GapTable>,
    pub loaded: LoadedStatic,
    /// The gap model's corner curves, for the run's gap model
    /// (`Prepared::gap_model`) without a second tabulation.
    pub corners: std::sync::Arc<stiffness::loaded::Corners>,
}

/// Geometry and contact pieces computed once per key and shared by the runs
/// that ask for them (threads of a sweep: the first computes, the others
/// wait for it). A few recent keys are kept: sweeps vary their last axis
/// fastest, so consecutive points share a geometry.
pub struct Cache {
    pub(super) geometry: Memo<Geometry>,
    pub(super) contact: Memo<Contact>,
}

impl Default for Cache {
    fn default() -> Self {
        // Two keys per worker thread in flight, and two spare.
        Cache::with_capacity(2 * rayon::current_num_threads() + 2)
    }
}

impl Cache {
    /// A cache that keeps the `n` most recently asked keys of each kind.
    pub fn with_capacity(n: usize) -> Cache {
        Cache {
            geometry: Memo::new(n),
            contact: Memo::new(n),
        }
    }

    /// Computations done (misses) and answers given from the cache (hits),
    /// geometry and contact together.
    pub fn counts(&self) -> (u64, u64) {
        let (a, b) = (self.geometry.counts(), self.contact.counts());
        (a.0 + b.0, a.1 + b.1)
    }
}

/// A value computed once by whichever caller asks first.
type Slot<T> = Arc<OnceLock<Arc<T>>>;

/// A bounded map from keys to values computed once (most recent last).
pub(super) struct Memo<T> {
    entries: Mutex<std::collections::VecDeque<(String, Slot<T>)>>,
    capacity: usize,
    misses: std::sync::atomic::AtomicU64,
    hits: std::sync::atomic::AtomicU64,
}

impl<T> Memo<T> {
    fn new(capacity: usize) -> Memo<T> {
        Memo {
            entries: Mutex::new(Default::default()),
            capacity: capacity.max(1),
            misses: Default::default(),
            hits: Default::default(),
        }
    }

    fn counts(&self) -> (u64, u64) {
        use std::sync::atomic::Ordering::Relaxed;
        (self.misses.load(Relaxed), self.hits.load(Relaxed))
    }

    /// The value for `key`, computed by `f` if no other caller has it.
    pub(super) fn get(&self, key: String, f: impl FnOnce() -> T) -> Arc<T> {
        use std::sync::atomic::Ordering::Relaxed;
        let cell = {
            // A poisoned lock only means another thread panicked while
            // holding it; the queue itself is always consistent.
            let mut e = self.entries.lock().unwrap_or_else(|p| p.into_inner());
            match e.iter().position(|(k, _)| *k == key) {
                Some(i) => {
                    let entry = e.remove(i).map(|x| x.1).unwrap_or_default();
                    e.push_back((key, entry.clone()));
                    entry
                }
                None => {
                    if e.len() >= self.capacity {
                        e.pop_front();
                    }
                    let entry: Slot<T> = Default::default();
                    e.push_back((key, entry.clone()));
                    entry
                }
            }
        };
        let mut computed = false;
        let v = cell
            .get_or_init(|| {
                computed = true;
                Arc::new(f())
            })
            .clone();
        if computed {
            self.misses.fetch_add(1, Relaxed);
        } else {
            self.hits.fetch_add(1, Relaxed);
        }
        v
    }
}

/// Key of everything [`Geometry`] depends on. Debug output of floats is
/// exact (shortest round trip), so equal keys mean equal inputs.
pub(super) fn geometry_key(case: &Case) -> String {
    format!(
        "{:?}|{:?}|{:?}|{:?}",
        case.pair, case.material, case.model, case.faults
    )
}

/// Key of everything [`Contact`] depends on beyond the geometry.
pub(super) fn contact_key(case: &Case) -> String {
    format!(
        "{}|{:?}|{:?}",
        geometry_key(case),
        case.modifications,
        case.operating.pinion_torque_nm
    )
}

/// Mesh resolution of the 3D solids of a case: automatic from the pair,
/// with the model's overrides.
pub fn mesh_resolution(case: &Case) -> MeshResolution {
    let mut r = MeshResolution::auto(&case.pair, case.model.mesh_flank_points);
    if let Some(l) = case.model.mesh_axial_layers {
        r.axial_layers = l;
    }
    r
}

/// The 3D solids of pinion and gear at the case's resolution.
pub fn solids(case: &Case) -> [GearMesh; 2] {
    let faults = FaultMap::new(&case.faults);
    let res = mesh_resolution(case);
    [Member::Pinion, Member::Gear].map(|m| mesh::build(&case.pair, m, &faults, res))
}

pub(super) fn geometry_of(case: &Case, meshes: &[GearMesh; 2]) -> Geometry {
    let rho = case.material.density_kg_m3;
    Geometry {
        bodies: [0, 1].map(|i| mass::body_props(&meshes[i], rho)),
        stiffness: Arc::new(stiffness::report(case)),
    }
}

pub(super) fn contact_of(case: &Case, st: &StiffnessReport) -> Contact {
    let gm = gap_model(case, st);
    let (healthy, faulty) = gap_tables_of(&gm, case, st);
    let f = case.operating.pinion_torque_nm / case.pair.gears[0].base_radius_m;
    let dtheta = case.model.angle_step_rad;
    let loaded = LoadedStatic {
        gap_limit_m: healthy.gap_limit_m,
        healthy: stiffness::loaded::static_analysis(&gm, false, st.healthy.revolutions, dtheta, f),
        faulty: st
            .faulty
            .as_ref()
            .map(|c| stiffness::loaded::static_analysis(&gm, true, c.revolutions, dtheta, f)),
    };
    Contact {
        healthy,
        faulty,
        loaded,
        corners: gm.corners(),
    }
}
