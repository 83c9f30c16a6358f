//! Issue 28: the frequency response by continuation (`gearscope response`,
//! [`gearscope::response`]). Runs without Rerun.

mod common;

use common::preset;
use gearscope::response::{Branch, Direction, Point, frequency_response, parse_speeds};

fn branch(points: &[Point], b: Branch) -> Vec<&Point> {
    points.iter().filter(|p| p.branch == b).collect()
}

/// The speed of the largest RMS DTE, refined by the parabola through the
/// three points around it (evenly spaced speeds).
fn peak_rpm(points: &[&Point]) -> f64 {
    let i = (0..points.len())
        .max_by(|&a, &b| points[a].dte_rms_m.total_cmp(&points[b].dte_rms_m))
        .expect("points");
    assert!(
        i > 0 && i + 1 < points.len(),
        "the peak is at the sweep's end"
    );
    let (a, b, c) = (points[i - 1], points[i], points[i + 1]);
    let h = b.rpm - a.rpm;
    let (ya, yb, yc) = (a.dte_rms_m, b.dte_rms_m, c.dte_rms_m);
    b.rpm + 0.5 * h * (ya - yc) / (ya - 2.0 * yb + yc)
}

/// Where the RMS DTE crosses `level` between neighbouring points (linear in between).
fn crossings(points: &[&Point], level: f64) -> Vec<f64> {
    points
        .windows(2)
        .filter(|w| (w[0].dte_rms_m - level) * (w[1].dte_rms_m - level) < 0.0)
        .map(|w| {
            let t = (level - w[0].dte_rms_m) / (w[1].dte_rms_m - w[0].dte_rms_m);
            w[0].rpm + t * (w[1].rpm - w[0].rpm)
        })
        .collect()
}

/// The seed pair at 500 N·m never loses contact near its primary resonance:
/// the response peaks within 3 % of the linear natural frequency at the
/// loaded mean stiffness (`f_m = f_n`), its half-power width is the 2 ζ of a
/// damped oscillator with the mesh damping ratio (ζ = 0.1) within 15 %, and
/// up and down give the same curve (one attractor per speed).
#[test]
fn without_contact_loss_the_peak_is_the_linear_resonance_and_both_ways_agree() {
    let case = preset("seed");
    let speeds = parse_speeds("14000:28000:15").expect("speeds");
    let c = &frequency_response(&case, &[500.0], &speeds, Direction::Both, false, &|| {})
        .expect("response")[0];
    let up = branch(&c.points, Branch::Up);
    let down = branch(&c.points, Branch::Down);
    assert!(
        c.points
            .iter()
            .all(|p| p.contact_loss_fraction == 0.0 && p.settled)
    );
    let peak = peak_rpm(&up);
    let expected = c.linear.primary_resonance_rpm;
    eprintln!(
        "peak {peak:.0} rpm, linear {expected:.0} rpm ({:.0} Hz; nominal mean {:.0} Hz)",
        c.linear.natural_frequency_hz, c.linear.natural_frequency_nominal_mean_hz
    );
    assert!((peak / expected - 1.0).abs() < 0.03, "{peak} vs {expected}");
    let top = up.iter().map(|p| p.dte_rms_m).fold(0.0, f64::max);
    let x = crossings(&up, top / 2f64.sqrt());
    assert_eq!(x.len(), 2, "half-power crossings {x:?}");
    let width = (x[1] - x[0]) / peak;
    let zeta = case.dynamics.mesh_damping_ratio;
    eprintln!(
        "half-power width {:.1} % (2ζ = {:.1} %)",
        width * 100.0,
        200.0 * zeta
    );
    assert!((width / (2.0 * zeta) - 1.0).abs() < 0.15, "{width}");
    for (u, d) in up.iter().zip(down.iter().rev()) {
        assert_eq!(u.rpm, d.rpm);
        assert!(
            (u.dte_peak_m / d.dte_peak_m - 1.0).abs() < 1e-4,
            "{} rpm: {} vs {}",
            u.rpm,
            u.dte_peak_m,
            d.dte_peak_m
        );
    }
    assert!(c.hysteresis_rpm.is_empty() && c.jumps.is_empty());
}

/// At 20 N·m the seed pair loses contact near resonance: the softening
/// mesh (less stiffness while the flanks are apart) bends the peak towards
/// lower speed and the two directions part: hysteresis. Where neither
/// branch loses contact, they agree.
#[test]
fn a_light_load_loses_contact_near_resonance_and_the_directions_part() {
    let case = preset("seed");
    let speeds = parse_speeds("17000:22000:11").expect("speeds");
    let c = &frequency_response(&case, &[20.0], &speeds, Direction::Both, false, &|| {})
        .expect("response")[0];
    let up = branch(&c.points, Branch::Up);
    let mut down = branch(&c.points, Branch::Down);
    down.reverse();
    let lost = up.iter().filter(|p| p.contact_loss_fraction > 0.0).count();
    eprintln!(
        "contact lost at {lost} of {} speeds going up; hysteresis at {:?} rpm; jumps {:?}",
        up.len(),
        c.hysteresis_rpm,
        c.jumps
    );
    assert!(lost >= 2, "no contact loss near resonance");
    assert!(!c.hysteresis_rpm.is_empty(), "up and down coincide");
    for (u, d) in up.iter().zip(&down) {
        if u.contact_loss_fraction == 0.0 && d.contact_loss_fraction == 0.0 {
            assert!(
                (u.dte_peak_m / d.dte_peak_m - 1.0).abs() < 1e-3,
                "{} rpm without contact loss: {} vs {}",
                u.rpm,
                u.dte_peak_m,
                d.dte_peak_m
            );
        }
    }
    // Contact loss lowers the mean stiffness: the largest response lies
    // below the linear resonance speed.
    assert!(peak_rpm(&up) < c.linear.primary_resonance_rpm);
}

/// Each point after the first starts from the previous one's final state,
/// and that start is close to the next attractor: with light damping
/// (ζ = 0.01, a transient that lasts tens of revolutions) it settles in fewer
/// revolutions than a start from the static state, on the same attractor.
#[test]
fn continuation_starts_each_point_from_the_last_and_settles_sooner() {
    let case = common::with("seed", |t| {
        *t = t.replace("mesh_damping_ratio = 0.10", "mesh_damping_ratio = 0.01")
    });
    let speeds = parse_speeds("15000:15200:2").expect("speeds");
    let c = &frequency_response(&case, &[500.0], &speeds, Direction::Up, false, &|| {})
        .expect("response")[0];
    let fresh = &frequency_response(
        &case,
        &[500.0],
        &[15200.0, 15300.0],
        Direction::Up,
        false,
        &|| {},
    )
    .expect("fresh")[0]
        .points[0];
    let (first, second) = (&c.points[0], &c.points[1]);
    assert!(!first.continued && second.continued && !fresh.continued);
    eprintln!(
        "settling at 15200 rpm: {:.0} revolutions continued, {:.0} from the static state",
        second.settle_revolutions, fresh.settle_revolutions
    );
    assert!(second.settle_revolutions < fresh.settle_revolutions);
    assert!((second.dte_peak_m / fresh.dte_peak_m - 1.0).abs() < 1e-4);
}
