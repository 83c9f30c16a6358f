//! `gearscope contact`: static loaded tooth contact for one or several torques.

use super::table::{Fixed, Sci, write_table};
use super::*;

#[derive(Debug, Args)]
pub(crate) struct ContactArgs {
    #[command(flatten)]
    pub report: Report,
    /// Pinion torque(s) in N·m (repeat the option or give a comma list);
    /// default: the run file's torque.
    #[arg(long = "torque-nm", value_delimiter = ',', num_args = 1.., allow_negative_numbers = true)]
    pub torque_nm: Vec<f64>,
    /// Write the curves over the pinion angle (LTE, tangent stiffness,
    /// unloaded TE, pair loads) for every torque as CSV.
    #[arg(long, value_name = "PATH")]
    pub csv: Option<PathBuf>,
}

pub(crate) fn cmd_contact(a: ContactArgs) -> Result<()> {
    let case = load(&a.report.source)?;
    if let Some(p) = &a.csv {
        gearscope::io::check_writable_target(p)?;
    }
    let torques = if a.torque_nm.is_empty() {
        vec![case.operating.pinion_torque_nm]
    } else {
        a.torque_nm.clone()
    };
    within_budget("contact", &gearscope::budget::contact(&case, torques.len()))?;
    let r = gearscope::contact::report(&case, &torques);
    if a.report.json {
        println!("{}", serde_json::to_string_pretty(&r)?);
    } else {
        print!("{}", gearscope::contact::markdown(&r));
    }
    if let Some(p) = &a.csv {
        write_contact_csv(p, &r)?;
        if !a.report.json {
            println!("wrote {}", p.display());
        }
    }
    Ok(())
}

pub(crate) fn write_contact_csv(path: &Path, r: &gearscope::contact::ContactReport) -> Result<()> {
    gearscope::io::write_atomic(path, |w| {
        let curves: Vec<(f64, &str, &gearscope::stiffness::loaded::StaticAnalysis)> = r
            .loads
            .iter()
            .flat_map(|l| {
                ["healthy", "faulty"]
                    .into_iter()
                    .zip(&l.curves)
                    .filter_map(move |(n, c)| c.as_ref().map(|c| (l.torque_nm, n, c)))
            })
            .collect();
        let n = curves
            .iter()
            .map(|c| c.2.angle_rad.len())
            .max()
            .unwrap_or(0);
        let mut header = vec!["pinion_angle_deg".to_string()];
        for (t, name, c) in &curves {
            header.extend(
                ["lte_um", "tangent_n_per_m", "unloaded_te_um"]
                    .iter()
                    .map(|q| format!("{name}_{t}nm_{q}")),
            );
            header.extend((0..c.pair_load_n.len()).map(|j| format!("{name}_{t}nm_pair{j}_load_n")));
        }
        let rows = (0..n).map(|i| {
            let ang = curves
                .iter()
                .find(|c| c.2.angle_rad.len() == n)
                .map_or(0.0, |c| c.2.angle_rad[i]);
            let mut row = vec![Fixed::<4>(ang.to_degrees()).to_string()];
            for (_, _, c) in &curves {
                let k = i % c.angle_rad.len();
                row.push(Fixed::<5>(c.lte_m[k] * 1e6).to_string());
                row.push(Sci::<6>(c.tangent_n_per_m[k]).to_string());
                row.push(Fixed::<5>(c.unloaded_te_m[k] * 1e6).to_string());
                row.extend(
                    c.pair_load_n
                        .iter()
                        .map(|col| Fixed::<3>(col[k]).to_string()),
                );
            }
            row
        });
        write_table(w, header, rows)
    })?;
    Ok(())
}
